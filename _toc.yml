# Table of contents (jupyter-book v1). Problems are listed in problem order.
format: jb-book
root: book/intro
parts:
  - caption: Background
    chapters:
      - file: book/solvers
  - caption: Problems
    chapters:
      - file: book/problems/p6_01_disk_viscous_friction
      - file: book/problems/p6_02_disk_dry_friction
      - file: book/problems/p6_03_mass_damper_pulse
      - file: book/problems/p6_04_mbk_pulse_lsim
      - file: book/problems/p6_05_ssr_step_lsim
      - file: book/problems/p6_06_base_excited_mbk
      - file: book/problems/p6_07_amplitude_ratio_sweep
      - file: book/problems/p6_08_rlc_circuit
      - file: book/problems/p6_09_rlc_lsim
  - caption: Reference
    chapters:
      - file: book/notes
      - file: book/reference
      - file: book/generated/claims
      - file: book/generated/blocks
      - file: book/generated/status

# Table of contents (jupyter-book v1). Problems are listed in problem order.
format: jb-book
root: book/intro
parts:
  - caption: Background
    chapters:
      - file: book/generated/get-the-code
      - file: book/solvers
      - file: book/stiffness
      - file: book/stiffness_627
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
      - file: book/problems/p6_10_nonlinear_rl_circuit
      - file: book/problems/p6_11_mass_one_sided_spring
      - file: book/problems/p6_12_nonlinear_linearized
      - file: book/problems/p6_13_stick_slip_friction
      - file: book/problems/p6_14_quarter_car_symmetric_damper
      - file: book/problems/p6_15_quarter_car_asymmetric_damper
      - file: book/problems/p6_16_washout_filter
      - file: book/problems/p6_17_washout_filter_lsim
      - file: book/problems/p6_18_coffee_cooling
      - file: book/problems/p6_19_wind_turbine
      - file: book/problems/p6_20_pantograph
      - file: book/problems/p6_21_dual_disk_pulses
      - file: book/problems/p6_22_locomotive_cars
      - file: book/problems/p6_23_quarter_car_bump
      - file: book/problems/p6_24_pneumatic_servo
      - file: book/problems/p6_25_room_heater
      - file: book/problems/p6_26_hydraulic_damper_incompressible
      - file: book/problems/p6_27_hydraulic_damper_compressible
      - file: book/problems/p6_28_electro_pneumatic_actuator
  - caption: Reference
    chapters:
      - file: book/notes
      - file: book/glossary
      - file: book/generated/topics
      - file: book/bibliography
      - file: book/reference
      - file: book/generated/claims
      - file: book/generated/blocks
      - file: book/generated/status

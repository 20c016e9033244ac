# Table of contents (jupyter-book v1). Problems are listed in problem order.
format: jb-book
root: book/intro
parts:
  - caption: Problems
    chapters:
      - file: book/problems/p6_01_disk_viscous_friction
  - caption: Reference
    chapters:
      - file: book/reference
      - file: book/status

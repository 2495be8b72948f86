# Table of contents (jupyter-book 1.x, format jb-book).
# Only files listed here are built (only_build_toc_files: true in _config.yml), and
# tests/test_book_files.py fails if a chapter under book/ is missing from this list
# or if an entry here has no file.
# The chapters are numbered in the sidebar and in their titles (numbered: 1, chapter level
# only), so the prose's "chapter 5" is the sidebar's "5."; with numfig, figures are numbered
# per chapter (Fig. 5.3). The reference pages after them are not numbered.
format: jb-book
root: book/index
parts:
  - caption: Chapters
    numbered: 1
    chapters:
      - file: book/01_introduction
      - file: book/02_quadruped
      - file: book/03_reward_and_metrics
      - file: book/04_learning_with_sac
      - file: book/05_gait_specification
      - file: book/06_trot_vs_gallop
      - file: book/07_joint_springs
      - file: book/08_beyond_the_paper
      - file: book/09_two_learners
      - file: book/10_energy_and_speed
  - caption: Play
    chapters:
      - file: book/play
  - caption: Reference
    chapters:
      - file: book/analysis_plan
      - file: book/teaching
      - file: book/lectures
      - file: book/glossary
      - file: book/api
        sections:
          - file: book/api/studies
          - file: book/api/analysis
          - file: book/api/runs
          - file: book/api/measure
          - file: book/api/sim
          - file: book/api/util
      - file: book/bibliography

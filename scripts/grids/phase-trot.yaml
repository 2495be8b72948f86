# Issue 30's `phase-trot` study: does a map that delays the right legs by half a stride give a
# trot, and what does it cost per metre? The delayed copy (`delayed-gallop`) with a delay of 5
# control steps (0.25 s: half the median stride of paper-ppo's speed-3 runs, 2.1 Hz), against
# the trot map and the gallop map at speed 3, ten seeds. The trot-map and gallop-map runs are
# paper-ppo's (same settings, same ids), so only the delayed map's ten runs are new.
#   quadlab sweep scripts/grids/phase-trot.yaml   (or scripts/grids/issue-30.py for both studies)
name: phase-trot
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
base: {algo: ppo, target_speed: 3.0}
conditions:
  - {gait: delayed-gallop, gait_delay: 5}
  - {gait: trot}
  - {gait: gallop}

# Issue 30's `top-speed` study: what caps the speed? PPO at target 6 m/s with four energy
# weights (0 lifts the energy term entirely), for each gait map, five seeds. The runs at
# weight 0.1 are the energy-speed grid's target-6 runs (same settings, same ids), so the
# sweep finds them finished. book/analysis_plan.md (amendment of 2026-12-19) fixes how the
# study is read: the highest reached speed per map and weight, and the motors' saturation.
#   quadlab sweep scripts/grids/top-speed.yaml   (or scripts/grids/issue-30.py for both studies)
name: top-speed
seeds: [0, 1, 2, 3, 4]
base: {algo: ppo, target_speed: 6.0}
grid:
  gait: [none, gallop, trot]
  energy_weight: [0.0, 0.01, 0.03, 0.1]

# PPO tuning variants beside the default setting (experiment ppo-tune): the two conditions
# whose return fell short of SAC's at 2M steps (gallop and no map, speed 3), trained
# (a) with a larger learning rate and (b) twice as long. Seed 0, as ppo-tune.
#   quadlab sweep scripts/grids/ppo-variants.yaml
seeds: [0]
base: {algo: ppo, target_speed: 3.0}
conditions:
  - {gait: gallop, learning_rate: 0.001}
  - {gait: none, learning_rate: 0.001}
  - {gait: gallop, total_steps: 4000000}
  - {gait: none, total_steps: 4000000}

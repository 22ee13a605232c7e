# Primary config of rankorder's Monty runs: tbp.monty's own config tree is on
# the search path, rankorder's experiments and modules are added beside it.
defaults:
  - _self_
  - constants: defaults
  - experiment: ???

hydra:
  searchpath:
    - pkg://tbp.monty.conf

# Set by rankorder.monty.run for every run.
rankorder:
  data_path: ???
  objects: ???
  rotations: ???
  seed: 0
  exploration_steps: 60
  max_eval_steps: 100
  # Monty steps per evaluation episode: ten per matching step, as Monty's t1000_e500_tot5000
  max_total_steps: ???
  # matching steps before any terminal condition is checked (Monty's constants.min_eval_steps)
  min_eval_steps: ${constants.min_eval_steps}
  output_dir: ???
  model_path: ""
  epochs: ???

experiment:
  config:
    do_eval: false
    do_train: false

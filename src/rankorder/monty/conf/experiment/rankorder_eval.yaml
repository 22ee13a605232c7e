# @package _global_
# Object recognition as tbp.monty's randrot_noise_10distinctobj_surf_agent_mujoco
# (its motor system, learning module, noise and termination), of a model
# trained by rankorder_train, with the arm's sensor and learning module.
defaults:
  - /monty: evidencegraph_exp1000_emin_t3
  - /monty/motor_system_config: surface_curvature_informed_goal1
  - /monty/learning_module: rankorder_stock
  - /monty/sensor_module: rankorder_stock
  - /monty/connectivity: 1lm_1sm
  - /environment: mujoco_ycb_surf_agent
  - /env_interface/transform: missing_depthto3d_sensor2_semantic0_clip
  - /logging: basic_info_monty_runs
  - /telemetry: warning

experiment:
  _target_: rankorder.monty.experiments.Recognition
  config:
    do_eval: true
    show_sensor_output: false
    n_train_epochs: 0
    n_eval_epochs: ${rankorder.epochs}
    model_name_or_path: ${rankorder.model_path}
    seed: ${rankorder.seed}
    monty_config:
      monty_args:
        num_exploratory_steps: ${rankorder.exploration_steps}
        min_eval_steps: ${rankorder.min_eval_steps}
    supervised_lm_ids: []
    python_log_level: WARNING
    environment:
      env_init_args:
        data_path: ${rankorder.data_path}
    eval_env_interface_args:
      object_names: ${rankorder.objects}
      object_init_sampler:
        _target_: tbp.monty.frameworks.environments.object_init_samplers.Predefined
        rotations: ${rankorder.rotations}
    eval_env_interface_class: ${monty.class:tbp.monty.experiment.environment.OneObjectPerEpisodeInterface}
    match_criterion:
      _target_: tbp.monty.experiment.match_criteria.AnyLMsMatch
      count: 1
    recognition_policy:
      _target_: tbp.monty.experiment.recognition_policy.ObjectRecognition
      max_train_steps: ${rankorder.exploration_steps}
      max_eval_steps: ${rankorder.max_eval_steps}
      max_total_steps: ${rankorder.max_total_steps}
    logging:
      python_log_level: WARNING
      python_log_to_stderr: false
      output_dir: ${rankorder.output_dir}
      run_name: eval

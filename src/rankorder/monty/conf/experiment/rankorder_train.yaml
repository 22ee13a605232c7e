# @package _global_
# Supervised pretraining as tbp.monty's only_surf_agent_training_10obj_mujoco
# (its motor system and step limits, no sensor noise), with the arm's sensor
# and learning module instead of its displacement LM, on rankorder's meshes.
defaults:
  - /monty: evidencegraph_exp1000_emin_t3
  - /monty/motor_system_config: surface_curvature_informed_goal0
  - /monty/learning_module: rankorder_stock
  - /monty/sensor_module: rankorder_stock
  - /monty/connectivity: 1lm_1sm
  - /environment: mujoco_ycb_surf_agent
  - /env_interface/transform: missing_depthto3d_sensor2_semantic0_clip
  - /logging: silent_warning_train
  - /telemetry: warning


experiment:
  _target_: rankorder.monty.experiments.Pretraining
  config:
    do_train: true
    show_sensor_output: false
    n_train_epochs: ${rankorder.epochs}
    n_eval_epochs: 0
    model_name_or_path: ''
    seed: ${rankorder.seed}
    supervised_lm_ids: all
    environment:
      env_init_args:
        data_path: ${rankorder.data_path}
    monty_config:
      monty_args:
        num_exploratory_steps: ${rankorder.exploration_steps}
        min_eval_steps: ${rankorder.min_eval_steps}
    train_env_interface_args:
      object_names: ${rankorder.objects}
      object_init_sampler:
        _target_: tbp.monty.frameworks.environments.object_init_samplers.Predefined
        rotations: ${rankorder.rotations}
    train_env_interface_class: ${monty.class:tbp.monty.experiment.environment.OneObjectPerEpisodeInterface}
    match_criterion:
      _target_: tbp.monty.experiment.match_criteria.AnyLMsMatch
      count: 1
    recognition_policy:
      _target_: tbp.monty.experiment.recognition_policy.AnyPolicy
      policies:
      - _target_: tbp.monty.experiment.recognition_policy.StepLimit
        min_train_steps: 3
        num_exploring_steps: ${rankorder.exploration_steps}
        max_train_steps: ${rankorder.exploration_steps}
        max_eval_steps: ${rankorder.max_eval_steps}
      - _target_: tbp.monty.experiment.recognition_policy.MaxTotalSteps
        max_total_steps: 6000
      - _target_: tbp.monty.experiment.recognition_policy.MontyIsDone
    logging:
      python_log_to_stderr: false
      output_dir: ${rankorder.output_dir}
      run_name: train

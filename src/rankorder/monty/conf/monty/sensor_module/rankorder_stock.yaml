# @package experiment.config.monty_config.sensor_modules
# tbp.monty's camera_surf_noise_raw1 (the sensor module of its
# randrot_noise_10distinctobj_surf_agent benchmark): its features, its
# standard noise and its change filter. rankorder.monty.run.compose sets the
# location noise of an evaluation (Monty's 2 mm unless a sweep says
# otherwise) and removes the noise from training, as Monty's pretraining has
# none. The view finder keeps no snapshots.
sensor_module_0:
  _target_: tbp.monty.frameworks.models.sensor_modules.CameraSM
  features: [pose_vectors, pose_fully_defined, on_object, object_coverage, min_depth, mean_depth, hsv,
             principal_curvatures, principal_curvatures_log]
  sensor_module_id: patch
  save_raw_obs: false
  delta_thresholds:
    on_object: 0
    distance: 0.01
  is_surface_sm: true
  noise_params:
    features:
      pose_vectors: 2
      hsv: 0.1
      principal_curvatures_log: 0.1
      pose_fully_defined: 0.01
    location: 0.002
sensor_module_1:
  _target_: tbp.monty.experiment.sensor_module.ExperimentSensorModule
  sensor_module_id: view_finder
  sensor_id: view_finder
  transforms: []

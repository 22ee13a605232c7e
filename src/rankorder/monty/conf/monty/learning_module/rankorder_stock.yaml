# @package experiment.config.monty_config.learning_modules
# tbp.monty's randrot_noise_10distinctobj_surf_agent learning module, unchanged
# (EvidenceGraphLM, burst sampling over 10 nearest neighbours). Every arm is
# this with the changes of rankorder.monty.run.ARMS applied.
defaults:
  - evidence_1lm_nn10_dod0025

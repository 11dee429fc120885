# The Passive baseline as the released code runs it: one forced-choice prompt over the start
# view, without the reference images (baseline_passive.py -> baseline_active.run_one with
# passive_mode), taken as it is.
method: passive
active:
  passive_forced: true

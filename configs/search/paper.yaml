# ParallelWorld with the paper's defaults: L = 15, gamma = 0.8, the alternating width schedule
# (odd steps wider early, then a stable width; even steps keep 1), and the paper's replay of
# the kept actions from their parents' snapshots (the default, `trust`, decides the same).
method: parallelworld
search:
  max_steps: 15
  gamma: 0.8
  replay: always
  schedule:
    kind: alternating

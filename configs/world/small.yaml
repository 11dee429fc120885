# Small, fast renders for tests and smoke runs.
world:
  render: {width: 96, height: 72}

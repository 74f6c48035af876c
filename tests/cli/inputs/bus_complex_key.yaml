buses:
  - {name: leg0, transport: inproc, nodes: [1], [x]: 1}

# All nine drives on one CAN FD bus: does not fit the 500 us cycle (see `rapr bus timing --config`).
buses:
  - {name: bus0, transport: socketcan, interface: can0, nominal_bitrate_bps: 1000000, data_bitrate_bps: 8000000, nodes: [1, 2, 3, 4, 5, 6, 7, 8, 9]}

# The default bus topology: one CAN FD bus per leg, three drives each, 1 / 8 Mbit/s with BRS.
# On a machine with CAN: `ip link add dev vcan0 type vcan; ip link set vcan0 mtu 72 up` (and vcan1,
# vcan2), or real interfaces can0..can2 set to the same bit rates.
buses:
  - {name: leg0, transport: socketcan, interface: vcan0, nominal_bitrate_bps: 1e400, data_bitrate_bps: 8000000, fd: true, brs: true, nodes: [1, 2, 3]}
  - {name: leg1, transport: socketcan, interface: vcan1, nominal_bitrate_bps: 1000000, data_bitrate_bps: 8000000, fd: true, brs: true, nodes: [4, 5, 6]}
  - {name: leg2, transport: socketcan, interface: vcan2, nominal_bitrate_bps: 1000000, data_bitrate_bps: 8000000, fd: true, brs: true, nodes: [7, 8, 9]}

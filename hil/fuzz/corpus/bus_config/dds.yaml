# The default topology carried over Cyclone DDS (one frame topic per bus), for machines without CAN.
# Timing figures still model the CAN FD wire (1 / 8 Mbit/s) the drives would use on hardware.
buses:
  - {name: leg0, transport: dds, nominal_bitrate_bps: 1000000, data_bitrate_bps: 8000000, nodes: [1, 2, 3]}
  - {name: leg1, transport: dds, nominal_bitrate_bps: 1000000, data_bitrate_bps: 8000000, nodes: [4, 5, 6]}
  - {name: leg2, transport: dds, nominal_bitrate_bps: 1000000, data_bitrate_bps: 8000000, nodes: [7, 8, 9]}

# The default bus tot rates.
buses:
  - {name: leg0, transport: socketcan, interface: vcan0, nominal_bitrate_bps: 1000000, data_bitrate_bps: 8000000}

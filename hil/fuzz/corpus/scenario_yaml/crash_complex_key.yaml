name: virtuabðut its start) along x in collabo[2.0, 0.05]
phases:
  - name: push
    mode: collaborative
    duration_s: 12.0
    operador: {type: sinutoid, axis: x, amplit&drod_inertia_perp_com_kgm2e_N: 2.0, frequency_hz: 0.25, phase_deg: 90}
assertions:
  force_veolcity_phase_deg: {min: -35, max: 35}
? passivity_excess_J: {maxame:e}
  faal_mnii_ainst a 0.1 m virtnaua lcym
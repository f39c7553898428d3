# The built-in default scenario of rths, written out (./rths run and ./rths simulate use these
# values when no --scenario is given; tests/rths_system/test_default_scenario.py keeps this file
# equal to the built-in defaults). Copy it, change what you study, and pass it with --scenario.
# SI units: m, kg, N, Pa, s, A, V. The meaning of each field and the source of each default are in
# docs/bridge.md (bridge, truck, dampers, run), docs/damper.md (plant), docs/controller.md (controller).
#
# bridge: report section 2.1, span 1 of the Cromwell Bridge as an Euler-Bernoulli beam
# truck:  section2 = the 275 kN five-axle truck of report section 2 (section3: the 310.3 kN truck of 3.3)
# dampers: 7 per end at 15 % of the span, 45 degrees, on 305x305x9.5 mm steel tube braces
# run.duration: null = truck crossing plus run.free_vibration seconds
bridge:
  length: 23.05
  mass_per_length: 11700.0
  E: 200000000000.0
  I: 0.156074
  damping_ratio: 0.05
  modes: 40
  strain_factor: 1.4808
  grid_points: 47
  ctrl_stations:
  - 0.25
  - 0.5
  - 0.75
  fe: {}
truck:
  name: section2
  speed: null
  weight: null
  normalize_axles: false
dampers:
  per_end: 7
  position_fraction: 0.15
  x: null
  angle_deg: 45.0
  damper_length: 1.47
  brace: true
  brace_length: null
  brace_E: 200000000000.0
  tube_width: 0.305
  tube_thickness: 0.0095
plant:
  amplifier:
    supply_voltage_V: 80.0
    tvs_clamp_V: 75.0
    max_duty: 1.0
    input_min_V: -5.0
    input_max_V: 5.0
    gain_A_per_V: 1.5
    current_limit_A: 7.5
    loop_gain_V_per_A: 40.0
    feedforward_resistance_ohm: 4.8
    substeps: 1
  coil:
    resistance_ohm: 4.8
    inductance_points:
    - - 1.0
      - 5.0
    - - 2.0
      - 3.0
  damper:
    model: table1
    m0_unit: kN*s^2/mm
    current_min_A: 0.0
    current_max_A: 2.5
    scheme: ros2
    substeps: 2
  actuator:
    model: servo
    delay_s: 0.005
    natural_frequency_Hz: 40.0
    damping_ratio: 0.7
    compensation: inverse
    compensation_delay_s: -1.0
  limits:
    stroke_m: 0.292
    velocity_m_per_s: 0.5
    force_N: 200000.0
    interlock_scope: all
controller:
  mode: semiactive
  design_modes: 3
  output_weighting: sum
  strain_weight: 1.0
  force_weight: 0.0001
  process_noise_kN: 10.0
  measurement_noise_ue: 1.0
  max_current_A: 7.5
  backdrive_current_A: 0.0
  hold_current_max_A: 2.5
  hold_band: 0.1
  hold_band_N: 50.0
  passive_off_current_A: 0.0
  passive_on_current_A: 2.5
run:
  dt: 0.0009765625
  duration: null
  free_vibration: 1.5
  method: zoh
  tolerance: 0.001

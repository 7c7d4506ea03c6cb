# Hercules 2.2 input of the closed-loop cross-check (tests/python/test_hercules.py): 3 x NREL 5 MW
# (FLORIS Gaussian wakes, precomputed every 300 s, 12-s turbine filter), 20 MW PVWatts on SRRL irradiance,
# 10 MW / 20 MWh BatterySimple, 15 min at 1 s, the hycon wind file. The controller is assigned in code.
name: hwb_cross_check
description: wind + solar + battery closed loop under an hwb supervisor
dt: 1.0
starttime_utc: "2024-06-24T16:59:08Z"
endtime_utc: "2024-06-24T17:14:08Z"
verbose: False
plant:
  interconnect_limit: 40000
wind_farm:
  component_type: WindFarm
  wake_method: precomputed
  floris_input_file: floris_input_gauss.yaml
  wind_input_filename: wind_input.ftr
  turbine_file_name: turbine_filter_model.yaml
  log_file_name: log_wind_sim.log
  log_channels: [power, turbine_powers, wind_speed_mean_background, turbine_power_setpoints]
  floris_update_time_s: 300.0
solar_farm:
  component_type: SolarPySAMPVWatts
  solar_input_filename: solar_input.ftr
  lat: 39.7442
  lon: -105.1778
  elev: 1829
  system_capacity: 20000
  tilt: 0
  losses: 0
  log_channels: [power, dni, ac_power_available, power_setpoint]
  initial_conditions: {power: 10000, dni: 1000, poa: 1000}
battery:
  component_type: BatterySimple
  size: 10000
  energy_capacity: 20000
  charge_rate: 10000
  discharge_rate: 10000
  max_SOC: 0.9
  min_SOC: 0.1
  allow_grid_power_consumption: False
  initial_conditions: {SOC: 0.5}
  log_channels: [power, soc, power_setpoint]
external_data:
  external_data_file: plant_ref.csv
  log_channels: [plant_power_reference]
controller:

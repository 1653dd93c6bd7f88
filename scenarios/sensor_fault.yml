description: >-
  A failing pose sensor: 1 mm of white noise on x and y from 10 s on, and 20 % of the samples
  lost from 12 s to 14 s. Run on systems/wmr_hil_loop.toml (the sensor sits between the plant
  and the controller).
defaults:
  model: sensor
events:
  - time: 10.0
    variable: sigma_xy
    action: override
    value: 1.0e-3
  - time: 12.0
    variable: dropout
    action: override
    value: 0.2
  - time: 14.0
    variable: dropout
    action: reset
end: 20.0

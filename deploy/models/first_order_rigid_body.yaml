# navrl sysid: closed-loop first-order model per axis (sim/first_order.h); fly it with sim.dynamics=first_order sim.first_order_params=THIS_FILE
source: navrl sysid --excite rigid_body --duration 300 --seed 1
u:
  gain: 1.0025783243599202
  time_constant_s: 0.18218771989569577
  dead_time_s: 0.12903290712694629
  saturation: 1000
  saturation_reached: false
  stddev: {gain: 0.0010580536453001746, time_constant_s: 0.00069095127877569858, dead_time_s: 0.00040868715137616955, saturation: 0}
  rmse: 0.036788025366662223
  rmse_hold: 0.58102226279946878
  samples: 5985
  windows: 75
w:
  gain: 1.0026197483868875
  time_constant_s: 0.22619543808849624
  dead_time_s: 0.029882773678758426
  saturation: 1000
  saturation_reached: false
  stddev: {gain: 0.0012328283248121891, time_constant_s: 0.00079156994302298001, dead_time_s: 0.00041644206378928689, saturation: 0}
  rmse: 0.040675475280259929
  rmse_hold: 0.49960409349839346
  samples: 5985
  windows: 75
r:
  gain: 1.0122981502463719
  time_constant_s: 0.062135118004305212
  dead_time_s: 0.031174951837239718
  saturation: 1000
  saturation_reached: false
  stddev: {gain: 0.00068709260487672796, time_constant_s: 0.00030687345841016772, dead_time_s: 0.00019315885879091904, saturation: 0}
  rmse: 0.032596862453907166
  rmse_hold: 0.60910392298953375
  samples: 5985
  windows: 75

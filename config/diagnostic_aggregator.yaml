# diagnostic_aggregator analyzers for wc_vibration's statuses on /diagnostics, for
#   ros2 run diagnostic_aggregator aggregator_node --ros-args --params-file <share>/wc_vibration/config/diagnostic_aggregator.yaml
# Status names follow diagnostic_updater: '<node name>: <task>' (vibration_node: 'wc_vibration: model', and
# 'wc_vibration: calibration' with a measured seat; bag_replay: 'bag_replay: <bag name>'), or with
# diagnostics.use_fqn (set by the launch file with a namespace) '/<namespace>/wc_vibration: model'. The
# analyzers match 'contains', so both forms land under the same path; test_node_graph checks these against the
# names the node and bag_replay publish. The exposure statuses are on ~/exposure/*, not on /diagnostics.
analyzers:
  ros__parameters:
    path: Wheelchair
    vibration_model:
      type: diagnostic_aggregator/GenericAnalyzer
      path: Vibration model
      contains: [ 'wc_vibration: ' ]
    bag_replay:
      type: diagnostic_aggregator/GenericAnalyzer
      path: Bag replay
      contains: [ 'bag_replay: ' ]

# The paper's pipeline (Fig. 3 and Sec. III). Node -> family; inputs wire `port: <node>.<port>`.
# Each node takes its plugin and params from the config group of its family
# (or of `config:`), e.g. `sampler=uniform`, `gtsp=glns` (the guide; `tour_gtsp=glns` the tour),
# `timeparam=casadi_nlp`.
nodes:
  scene: {family: scene}
  robot: {family: robot, inputs: {surfaces: scene.surfaces}}  # the surfaces size the vehicle box if asked
  collision: {family: collision, inputs: {obstacles: scene.obstacles, surfaces: scene.surfaces, robot: robot.robot}}
  # III-A: sampling, connectivity, clustering
  samples: {family: sampler, inputs: {surfaces: scene.surfaces}}
  connectivity: {family: connectivity, inputs: {samples: samples.samples}}
  clusters: {family: clusterer, inputs: {samples: samples.samples, adjacency: connectivity.adjacency}}
  # III-B: IK at exemplars, propagation to cluster points
  ik:
    family: ik
    inputs: {samples: samples.samples, adjacency: connectivity.adjacency, clusters: clusters.clusters,
             robot: robot.robot, collision: collision.collision}
  # III-C: HL-GTSP over exemplar IK families -> guide path
  hl_graph:
    family: hl_graph
    inputs: {ik: ik.ik, samples: samples.samples, adjacency: connectivity.adjacency, robot: robot.robot,
             collision: collision.collision, surfaces: scene.surfaces}
  guide: {family: gtsp, inputs: {instance: hl_graph.instance}}
  # III-D: LL-GTSP over all points with the guide's IK families -> coverage tour
  ll_graph:
    family: ll_graph
    inputs: {hl_tour: guide.tour, hl: hl_graph.hl, ik: ik.ik, samples: samples.samples,
             adjacency: connectivity.adjacency, robot: robot.robot, collision: collision.collision,
             surfaces: scene.surfaces}
  tour: {family: gtsp, config: tour_gtsp, inputs: {instance: ll_graph.instance}}  # its own solver settings
  path:
    family: assembly
    inputs: {tour: tour.tour, ll: ll_graph.ll, ik: ik.ik, samples: samples.samples, robot: robot.robot,
             collision: collision.collision}
  # III-E: time parameterisation; then independent verification and the Table I metrics
  trajectory: {family: timeparam, inputs: {path: path.path, robot: robot.robot}}
  report:
    family: verify
    inputs: {trajectory: trajectory.trajectory, path: path.path, robot: robot.robot,
             collision: collision.collision, surfaces: scene.surfaces}
  # the verified trajectory executed in closed loop in a physics engine (simulate=mujoco; none by default)
  simulate:
    family: simulate
    inputs: {trajectory: trajectory.trajectory, robot: robot.robot, surfaces: scene.surfaces,
             obstacles: scene.obstacles, report: report.report}
  # the verified trajectory with its robot: trajectory.mcap (ROS 2), the URDF robot in run.rrd
  playback:
    family: playback
    inputs: {trajectory: trajectory.trajectory, robot: robot.robot, report: report.report,
             simulation: simulate.simulation}

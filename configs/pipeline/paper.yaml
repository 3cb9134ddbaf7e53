# The paper's pipeline (Fig. 3). Node -> family; inputs wire `port: <node>.<port>`.
nodes:
  scene: {family: scene}
  robot: {family: robot}
  collision: {family: collision, inputs: {obstacles: scene.obstacles, robot: robot.robot}}
  samples: {family: sampler, inputs: {surfaces: scene.surfaces}}
  connectivity: {family: connectivity, inputs: {samples: samples.samples}}
  clusters: {family: clusterer, inputs: {samples: samples.samples, adjacency: connectivity.adjacency}}

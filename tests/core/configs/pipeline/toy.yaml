nodes:
  source: {family: toy_source}
  square: {family: toy_square, inputs: {vector: source.vector}}
  total: {family: toy_sum, inputs: {vector: square.vector}}

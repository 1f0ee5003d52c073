name: [unclosed
  bounds: {

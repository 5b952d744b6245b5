{image: a.pgm, resolution: 1e-3, origin: [1e300, -0, 0], occupied_thresh: 1, free_thresh: 0}

# fit module: see issue list; library target stockline::fit added when sources exist.

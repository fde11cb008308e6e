# calibrate module: see issue list; library target stockline::calibrate added when sources exist.

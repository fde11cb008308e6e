# dem module: see issue list; library target stockline::dem added when sources exist.

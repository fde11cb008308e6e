# growth module: see issue list; library target stockline::growth added when sources exist.

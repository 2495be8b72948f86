"""Small helpers every layer uses: argument checks with one wording (:mod:`.validate`),
crash-safe writes (:mod:`.io`) and the quick-mode switch (:mod:`.quick`)."""

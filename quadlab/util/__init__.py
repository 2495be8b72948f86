"""Small helpers every layer uses: argument checks with one wording (:mod:`.validate`),
crash-safe writes (:mod:`.io`), readers that take files as data, never code
(:mod:`.safe_files`), the quick-mode switch (:mod:`.quick`) and the chapters' glue, which
JupyterLab shows too (:mod:`.live_glue`)."""

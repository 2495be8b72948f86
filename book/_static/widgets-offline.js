// Loaded on pages with Jupyter widgets, after RequireJS and before the widgets' HTML manager
// (see nb_ipywidgets_js in _config.yml). Two bridges, so the widgets render from the
// book's own copy of the manager (book/_static/offline, scripts/fetch_web_assets.py):
(function () {
  "use strict";
  var here = document.currentScript ? document.currentScript.src : document.baseURI;

  // 1. The manager finds its icon fonts next to the AMD module "@jupyter-widgets/
  //    html-manager/dist/libembed-amd"; RequireJS would place that module under the
  //    page's own folder. Point it at the unpacked copy instead.
  if (window.require && window.require.config) {
    window.require.config({
      paths: {"@jupyter-widgets/html-manager/dist": new URL("offline/html-manager", here).href}
    });
  }

  // 2. The manager typesets widget labels through MathJax 2's MathJax.Hub.Queue; the book
  //    loads MathJax 3, which has no Hub. Whatever object window.MathJax becomes (the
  //    configuration Sphinx writes, then MathJax 3 itself, which replaces it) gets a small
  //    Hub that forwards "Typeset" jobs to MathJax 3 once it has started.
  var waiting = [];
  function flush() {
    var mj = window.MathJax;
    if (waiting.length && mj && mj.typesetPromise) mj.typesetPromise(waiting.splice(0));
  }
  var hub = {
    Queue: function () {
      for (var i = 0; i < arguments.length; i++) {
        var job = arguments[i];
        if (Array.isArray(job) && job[0] === "Typeset" && job[2]) waiting.push(job[2]);
      }
      var mj = window.MathJax;
      if (mj && mj.startup && mj.startup.promise) mj.startup.promise.then(flush);
    }
  };
  function withHub(value) {
    if (value && typeof value === "object" && !value.Hub) {
      try { value.Hub = hub; } catch (e) { /* a frozen object: leave it */ }
    }
    return value;
  }
  var current = withHub(window.MathJax || {});
  Object.defineProperty(window, "MathJax", {
    configurable: true,
    get: function () { return current; },
    set: function (value) { current = withHub(value); }
  });
  // Jobs queued before MathJax 3 has started are typeset when it has.
  var poll = setInterval(function () {
    var mj = window.MathJax;
    if (mj && mj.startup && mj.startup.promise) {
      clearInterval(poll);
      mj.startup.promise.then(flush);
    }
  }, 50);
})();

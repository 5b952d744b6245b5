// The first thing the page runs, a classic script loaded before the
// modules: on a deep link to a sweep (#/sweeps/ID) it asks vigild for the
// sweep, its report, the trial table's first page and the table's counts
// while the modules still load, so the page finds the answers waiting
// instead of asking once app.js has run. The sweeps list asks the same
// when a sweep's link is pointed at or focused (window.vigilPrefetchSweep,
// through api.js's prefetchSweep). Each answer is kept under its path in
// window.vigilPrefetch with the time it was asked; api.js takes each one
// once, within FRESH_MS (as long as vigild itself keeps a report), and
// asks again after that. The paths are the very ones the sweep page asks
// for (pages/sweep/results.js, pages/trial_table.js); a path that differs
// is simply asked again.
(function () {
  var FRESH_MS = 5000;
  var kept = window.vigilPrefetch = new Map();   // path -> {res: Promise<Response>, at}
  window.vigilPrefetchSweep = function (id) {
    var token = sessionStorage.getItem('vigil.token');
    if (token === null || typeof fetch !== 'function') return;
    var base = '/api/v1/sweeps/' + id;
    var paths = [base, base + '/results',
      base + '/trials?offset=0&page_size=50&order_by=index',
      base + '/trials?group_by=pm%2Calgorithm%2Cdistribution&filter=state%3Ddone',
      base + '/trials?page_size=1&filter=pm%3Dtrue', base + '/trials?page_size=1&filter=pm%3Dfalse'];
    var headers = token ? {Authorization: 'Bearer ' + token} : {};
    var now = performance.now();
    for (var i = 0; i < paths.length; ++i) {
      var had = kept.get(paths[i]);
      if (had && now - had.at < FRESH_MS) continue;
      var res = fetch(paths[i], {headers: headers, cache: 'no-store'});
      res.catch(function () {});   // api.js reports a failure when it takes the answer
      kept.set(paths[i], {res: res, at: now});
    }
  };
  window.vigilPrefetchFresh = FRESH_MS;
  var m = /^#\/sweeps\/(\d+)$/.exec(location.hash);
  if (m) window.vigilPrefetchSweep(m[1]);
})();

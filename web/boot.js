// The first thing the page runs, a classic script loaded before the
// modules: on a deep link to a sweep (#/sweeps/ID) it asks vigild for the
// sweep, its report, the trial table's first page and the table's counts
// while the modules still load, so the page finds the answers waiting
// instead of asking once app.js has run. Each answer is kept under its
// path in window.vigilPrefetch; api.js takes each one once, the first page
// only (app.js drops what is left when that page goes). The paths are the
// very ones the sweep page asks for (pages/sweep/results.js,
// pages/trial_table.js); a path that differs is simply asked again.
(function () {
  var m = /^#\/sweeps\/(\d+)$/.exec(location.hash);
  var token = sessionStorage.getItem('vigil.token');
  if (!m || token === null || typeof fetch !== 'function') return;
  var base = '/api/v1/sweeps/' + m[1];
  var paths = [base, base + '/results',
    base + '/trials?offset=0&page_size=50&order_by=index',
    base + '/trials?group_by=pm%2Calgorithm%2Cdistribution&filter=state%3Ddone',
    base + '/trials?page_size=1&filter=pm%3Dtrue', base + '/trials?page_size=1&filter=pm%3Dfalse'];
  var headers = token ? {Authorization: 'Bearer ' + token} : {};
  var kept = window.vigilPrefetch = new Map();
  for (var i = 0; i < paths.length; ++i) {
    var res = fetch(paths[i], {headers: headers, cache: 'no-store'});
    res.catch(function () {});   // api.js reports a failure when it takes the answer
    kept.set(paths[i], res);
  }
})();

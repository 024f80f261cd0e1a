// rgbdcal report: draws the charts and corner maps from the embedded results and starts the 3-D
// viewer. When done: <body data-status="ready" data-charts="N" data-viewer="...">, and every chart,
// corner map and the viewer's canvas carry data-rect="x,y,width,height" (page pixels).
(function () {
  'use strict';
  var C = RgbdcalCharts;
  var note = window.rgbdcalNoteError || function (m) { throw new Error(m); };
  var D = JSON.parse(document.getElementById('rgbdcal-data').textContent);

  function uniq(values) {
    var out = [];
    values.forEach(function (v) { if (v !== undefined && out.indexOf(v) < 0) out.push(v); });
    return out;
  }
  function methodColour(m) {
    var i = D.methods.indexOf(m);
    return C.palette[(i < 0 ? D.methods.length : i) % C.palette.length];
  }
  function dataset(name) {
    return D.datasets.filter(function (d) { return d.dataset === name; })[0];
  }
  function methodsOf(name) {
    var present = uniq(D.summary.filter(function (r) { return r.dataset === name; })
                           .map(function (r) { return r.method; }));
    return D.methods.filter(function (m) { return present.indexOf(m) >= 0; });
  }
  function valuesOf(name, key) {
    return uniq(D.summary.filter(function (r) { return r.dataset === name; })
                    .map(function (r) { return r[key]; }));
  }
  function select(parent, title, options, value, onchange) {
    var label = document.createElement('label');
    label.textContent = title;
    var s = document.createElement('select');
    options.forEach(function (o) {
      var e = document.createElement('option');
      e.value = o[0];
      e.textContent = o[1];
      s.appendChild(e);
    });
    s.value = value;
    s.addEventListener('change', function () { guarded(function () { onchange(s.value); }); });
    label.appendChild(s);
    parent.appendChild(label);
    return s;
  }
  function guarded(f) {
    try { f(); } catch (e) { note((e && e.stack) ? e.stack.split('\n')[0] : String(e)); }
  }
  function pick(list, preferred) {
    for (var i = 0; i < preferred.length; i++) if (list.indexOf(preferred[i]) >= 0) return preferred[i];
    return list[0];
  }
  var labels = {off: 'unfiltered', on: 'filtered'};

  // ------------------------------------------------------------------ charts
  var names = D.datasets.map(function (d) { return d.dataset; });
  var view = {dataset: names[0]};
  function defaults() {
    view.reference = pick(valuesOf(view.dataset, 'reference'),
                          [view.reference, 'truth', 'paper']);
    view.filters = pick(valuesOf(view.dataset, 'filters'), [view.filters, 'on', 'off']);
  }

  function drawCharts() {
    var root = document.getElementById('charts');
    root.innerHTML = '';
    var ds = dataset(view.dataset);
    if (!ds) return;
    var methods = methodsOf(view.dataset);
    var ref = view.reference, filt = view.filters;
    var suffix = ' (' + ref + ' reference, ' + labels[filt] + ')';
    var stats = ds.statistics || [];

    // RMSE per method and camera.
    var perCamera = stats.filter(function (r) {
      return r.camera !== undefined && r.reference === ref && r.filters === filt;
    });
    var cameras = uniq(perCamera.map(function (r) { return r.camera; })).sort(function (a, b) {
      return a - b;
    });
    C.bars(root, {
      name: 'rmse-per-camera', title: 'RMSE per method and camera, pooled over sets' + suffix,
      categories: cameras.map(function (c) { return 'cam ' + c; }), yLabel: 'RMSE (mm)',
      series: methods.map(function (m) {
        return {name: m, color: methodColour(m), values: cameras.map(function (c) {
          var row = perCamera.filter(function (r) { return r.method === m && r.camera === c; })[0];
          return row ? row.rmse_mm : NaN;
        })};
      })
    });

    // RMSE per set.
    var perSet = stats.filter(function (r) {
      return r.set !== undefined && r.reference === ref && r.filters === filt;
    });
    var sets = uniq(perSet.map(function (r) { return r.set; })).sort(function (a, b) {
      return a - b;
    });
    C.lines(root, {
      name: 'rmse-per-set', title: 'RMSE per set (stability over the sets)' + suffix,
      xLabel: 'set', yLabel: 'RMSE (mm)',
      xTicks: sets.map(function (s) { return [s, String(s)]; }),
      xMin: sets.length ? sets[0] - 0.5 : 0, xMax: sets.length ? sets[sets.length - 1] + 0.5 : 1,
      series: methods.map(function (m) {
        return {name: m, color: methodColour(m), markers: true,
                points: perSet.filter(function (r) { return r.method === m; })
                             .map(function (r) { return [r.set, r.rmse_mm]; })};
      })
    });

    // Histograms and CDFs of the pooled errors.
    var dists = (ds.distributions || []).filter(function (r) {
      return r.reference === ref && r.filters === filt;
    });
    var upper = 0;
    dists.forEach(function (d) {
      if (d.quantiles_mm && d.quantiles_mm.length > 99) upper = Math.max(upper, d.quantiles_mm[99]);
    });
    var binMax = dists.length ? dists[0].histogram.bin_mm * dists[0].histogram.counts.length : 1;
    upper = Math.min(binMax, Math.max(1, Math.ceil(upper)));
    C.lines(root, {
      name: 'histogram', title: 'Error histogram, pooled' + suffix, xLabel: 'error (mm)',
      yLabel: 'share per mm', xMin: 0, xMax: upper,
      series: methods.map(function (m) {
        var d = dists.filter(function (r) { return r.method === m; })[0];
        var points = [];
        if (d) {
          var h = d.histogram, total = h.overflow;
          h.counts.forEach(function (c) { total += c; });
          h.counts.forEach(function (c, k) {
            var v = total ? c / total / h.bin_mm : 0;
            points.push([k * h.bin_mm, v], [(k + 1) * h.bin_mm, v]);
          });
        }
        return {name: m, color: methodColour(m), points: points};
      })
    });
    C.lines(root, {
      name: 'cdf', title: 'Cumulative distribution of the errors, pooled' + suffix,
      xLabel: 'error (mm)', yLabel: 'share of pairs', xMin: 0, xMax: upper, yMin: 0, yMax: 1,
      series: methods.map(function (m) {
        var d = dists.filter(function (r) { return r.method === m; })[0];
        var q = d ? d.quantiles_mm : [];
        return {name: m, color: methodColour(m), points: q.map(function (v, k) {
          return [v, k / (q.length - 1)];
        })};
      })
    });

    // Filtered vs unfiltered.
    var variants = valuesOf(view.dataset, 'filters');
    if (variants.length > 1) {
      var series = [];
      ['off', 'on'].forEach(function (f, i) {
        ['pooled', 'mean_of_sets'].forEach(function (agg) {
          series.push({name: labels[f] + ', ' + agg.replace(/_/g, ' '),
                       color: C.palette[[7, 0, 8, 3][2 * i + (agg === 'pooled' ? 0 : 1)]],
                       values: methods.map(function (m) {
                         var row = D.summary.filter(function (r) {
                           return r.dataset === view.dataset && r.method === m &&
                                  r.reference === ref && r.filters === f && r.aggregation === agg;
                         })[0];
                         return row ? row.rmse_mm : NaN;
                       })});
        });
      });
      C.bars(root, {name: 'filters', title: 'RMSE unfiltered vs filtered (' + ref + ' reference)',
                    categories: methods, yLabel: 'RMSE (mm)', series: series});
    }

    // Pose errors per camera.
    var errors = (D.pose_errors || []).filter(function (e) { return e.dataset === view.dataset; });
    if (errors.length) {
      var f0 = errors[0].filters;
      errors = errors.filter(function (e) { return e.filters === f0; });
      var cams = uniq(errors.map(function (e) { return e.camera; })).sort(function (a, b) {
        return a - b;
      });
      var poseMethods = methods.filter(function (m) {
        return m !== 'truth' && errors.some(function (e) { return e.method === m; });
      });
      ['translation_mm', 'rotation_deg'].forEach(function (key) {
        C.bars(root, {
          name: 'pose-' + key, yLabel: key === 'translation_mm' ? 'mm' : 'deg',
          title: 'Pose error vs truth per camera, mean over sets: ' +
                 (key === 'translation_mm' ? 'camera centre (mm)' : 'rotation (deg)'),
          categories: cams.map(function (c) { return 'cam ' + c; }),
          series: poseMethods.map(function (m) {
            return {name: m, color: methodColour(m), values: cams.map(function (c) {
              var rows = errors.filter(function (e) { return e.method === m && e.camera === c; });
              if (!rows.length) return NaN;
              return rows.reduce(function (s, e) { return s + e[key]; }, 0) / rows.length;
            })};
          })
        });
      });
    }
    markRects();
  }

  function chartControls() {
    var bar = document.getElementById('chart-controls');
    bar.innerHTML = '';
    defaults();
    select(bar, 'dataset', names.map(function (n) { return [n, n]; }), view.dataset, function (v) {
      view.dataset = v;
      chartControls();
      drawCharts();
    });
    select(bar, 'reference', valuesOf(view.dataset, 'reference').map(function (r) {
      return [r, r];
    }), view.reference, function (v) { view.reference = v; drawCharts(); });
    select(bar, 'depth', valuesOf(view.dataset, 'filters').map(function (f) {
      return [f, labels[f] || f];
    }), view.filters, function (v) { view.filters = v; drawCharts(); });
  }

  // ------------------------------------------------------------------ corner maps
  var corner = {dataset: names[0]};
  function cornerDefaults() {
    var methods = methodsOf(corner.dataset);
    corner.method = pick(methods, [corner.method].concat(methods.filter(function (m) {
      return m !== 'truth';
    })));
    corner.reference = pick(valuesOf(corner.dataset, 'reference'),
                            [corner.reference, 'truth', 'paper']);
    corner.filters = pick(valuesOf(corner.dataset, 'filters'), [corner.filters, 'on', 'off']);
  }

  function drawCorners() {
    var root = document.getElementById('corner-maps');
    root.innerHTML = '';
    var ds = dataset(corner.dataset);
    if (!ds || !ds.boards) return;
    var rows = (ds.corner_errors || []).filter(function (r) {
      return r.method === corner.method && r.reference === corner.reference &&
             r.filters === corner.filters;
    });
    // One colour scale for every face, from the 5th to the 95th percentile of the corners' RMSE.
    var all = [];
    rows.forEach(function (r) { all = all.concat(r.rmse_mm); });
    all.sort(function (a, b) { return a - b; });
    var scaleMin = all.length ? all[Math.floor(0.05 * (all.length - 1))] : 0;
    var scaleMax = all.length ? all[Math.floor(0.95 * (all.length - 1))] : 1;
    if (!(scaleMax > scaleMin + 0.05)) scaleMax = scaleMin + 0.05;
    ds.boards.forEach(function (board) {
      var row = rows.filter(function (r) { return r.board === board.name; })[0];
      var values = {};
      if (row) {
        row.labels.forEach(function (label, i) {
          values[label] = {rmse_mm: row.rmse_mm[i], pairs: row.pairs[i]};
        });
      }
      C.cornerMap(root, {name: 'corners-' + board.name, board: board, values: values,
                         scaleMin: scaleMin, scaleMax: scaleMax,
                         title: board.name + ' face: ' + corner.method + ' vs ' +
                                corner.reference + ', ' + labels[corner.filters] +
                                (row ? '' : ' (no pairs)')});
    });
    markRects();
  }

  function cornerControls() {
    var bar = document.getElementById('corner-controls');
    bar.innerHTML = '';
    cornerDefaults();
    select(bar, 'dataset', names.map(function (n) { return [n, n]; }), corner.dataset,
           function (v) { corner.dataset = v; cornerControls(); drawCorners(); });
    select(bar, 'method', methodsOf(corner.dataset).map(function (m) { return [m, m]; }),
           corner.method, function (v) { corner.method = v; drawCorners(); });
    select(bar, 'reference', valuesOf(corner.dataset, 'reference').map(function (r) {
      return [r, r];
    }), corner.reference, function (v) { corner.reference = v; drawCorners(); });
    select(bar, 'depth', valuesOf(corner.dataset, 'filters').map(function (f) {
      return [f, labels[f] || f];
    }), corner.filters, function (v) { corner.filters = v; drawCorners(); });
  }

  // ------------------------------------------------------------------ status
  function rectOf(e) {
    var r = e.getBoundingClientRect();
    return [r.left + window.scrollX, r.top + window.scrollY, r.width, r.height]
        .map(Math.round).join(',');
  }
  function markRects() {
    Array.prototype.forEach.call(document.querySelectorAll('.chart'), function (e) {
      e.setAttribute('data-rect', rectOf(e));
    });
    var canvas = document.querySelector('#viewer canvas');
    if (canvas) canvas.setAttribute('data-rect', rectOf(canvas));
  }

  guarded(function () { chartControls(); drawCharts(); });
  guarded(function () { cornerControls(); drawCorners(); });
  guarded(function () { RgbdcalViewer.init(D, note); });
  guarded(markRects);
  document.body.setAttribute('data-charts',
                             String(document.querySelectorAll('#charts .chart').length));
  document.body.setAttribute('data-corner-maps',
                             String(document.querySelectorAll('#corner-maps .chart').length));
  document.body.setAttribute('data-page-height',
                             String(document.documentElement.scrollHeight));
  document.body.setAttribute('data-status', 'ready');
})();

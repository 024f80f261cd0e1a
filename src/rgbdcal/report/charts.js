// rgbdcal report: small hand-written SVG charts (bars, lines, corner maps). No dependencies.
var RgbdcalCharts = (function () {
  'use strict';
  var SVG = 'http://www.w3.org/2000/svg';
  var PALETTE = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#e377c2',
                 '#17becf', '#bcbd22', '#7f7f7f'];

  function svgEl(tag, attrs, parent) {
    var e = document.createElementNS(SVG, tag);
    for (var k in attrs) {
      if (Object.prototype.hasOwnProperty.call(attrs, k)) e.setAttribute(k, attrs[k]);
    }
    if (parent) parent.appendChild(e);
    return e;
  }

  function text(parent, x, y, content, attrs) {
    var t = svgEl('text', Object.assign({x: x, y: y}, attrs || {}), parent);
    t.textContent = content;
    return t;
  }

  function niceStep(span, count) {
    var raw = span / Math.max(1, count);
    var power = Math.pow(10, Math.floor(Math.log10(raw)));
    var steps = [1, 2, 2.5, 5, 10];
    for (var i = 0; i < steps.length; i++) {
      if (steps[i] * power >= raw) return steps[i] * power;
    }
    return 10 * power;
  }

  function ticks(lo, hi, count) {
    if (!(hi > lo)) hi = lo + 1;
    var step = niceStep(hi - lo, count);
    var out = [];
    for (var v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) {
      out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    }
    return out;
  }

  function fmt(v) {
    if (!isFinite(v)) return '';
    var a = Math.abs(v);
    if (a === 0) return '0';
    if (a >= 100) return v.toFixed(0);
    if (a >= 10) return v.toFixed(1);
    if (a >= 1) return v.toFixed(2).replace(/0$/, '');
    return v.toPrecision(2);
  }

  // Legend entries laid out in rows between left and right: [[{s, x}]].
  function legendRows(series, left, right) {
    var rows = [[]], x = left;
    series.forEach(function (s) {
      var w = 22 + 6.5 * s.name.length;
      if (x + w > right && rows[rows.length - 1].length) { rows.push([]); x = left; }
      rows[rows.length - 1].push({s: s, x: x});
      x += w;
    });
    return rows;
  }

  // A chart card: <div class=chart data-chart=name><h4>title</h4><svg/></div>, with room at the
  // bottom for the x axis and the legend's rows.
  function frame(container, name, title, width, height, series) {
    var rows = legendRows(series || [], 52, width - 12);
    height += 14 * (rows.length - 1);
    var div = document.createElement('div');
    div.className = 'chart';
    div.setAttribute('data-chart', name);
    var h = document.createElement('h4');
    h.textContent = title;
    div.appendChild(h);
    var svg = svgEl('svg', {width: width, height: height, viewBox: '0 0 ' + width + ' ' + height});
    div.appendChild(svg);
    container.appendChild(div);
    return {div: div, svg: svg, width: width, height: height, rows: rows,
            left: 52, right: width - 12, top: 10, bottom: height - 44 - 14 * rows.length};
  }

  function yAxis(f, lo, hi, label) {
    var scale = function (v) { return f.bottom - (v - lo) / (hi - lo) * (f.bottom - f.top); };
    var grid = svgEl('g', {'class': 'grid'}, f.svg);
    var axis = svgEl('g', {'class': 'axis'}, f.svg);
    ticks(lo, hi, 5).forEach(function (v) {
      var y = scale(v);
      svgEl('line', {x1: f.left, x2: f.right, y1: y, y2: y}, grid);
      text(axis, f.left - 5, y + 4, fmt(v), {'text-anchor': 'end'});
    });
    svgEl('line', {x1: f.left, x2: f.left, y1: f.top, y2: f.bottom}, axis);
    svgEl('line', {x1: f.left, x2: f.right, y1: f.bottom, y2: f.bottom}, axis);
    text(axis, 12, (f.top + f.bottom) / 2, label,
         {'text-anchor': 'middle', transform: 'rotate(-90 12 ' + (f.top + f.bottom) / 2 + ')'});
    return scale;
  }

  function legend(f) {
    var g = svgEl('g', {'class': 'legend'}, f.svg);
    f.rows.forEach(function (row, r) {
      var y = f.height - 10 - 14 * (f.rows.length - 1 - r);
      row.forEach(function (e) {
        svgEl('rect', {x: e.x, y: y - 9, width: 10, height: 10, fill: e.s.color}, g);
        text(g, e.x + 14, y, e.s.name);
      });
    });
  }

  function emptyNote(f, message) {
    text(f.svg, (f.left + f.right) / 2, (f.top + f.bottom) / 2, message,
         {'text-anchor': 'middle', 'class': 'empty'});
  }

  // opts: {name, title, categories, series: [{name, color, values}], yLabel, width, height}.
  function bars(container, opts) {
    var f = frame(container, opts.name, opts.title, opts.width || 520, opts.height || 300,
                  opts.series);
    var max = 0;
    opts.series.forEach(function (s) {
      s.values.forEach(function (v) { if (isFinite(v)) max = Math.max(max, v); });
    });
    var marks = 0;
    if (!(max > 0)) {
      emptyNote(f, 'no data');
    } else {
      var y = yAxis(f, 0, max * 1.08, opts.yLabel);
      var groups = opts.categories.length, n = opts.series.length;
      var gw = (f.right - f.left) / groups, bw = Math.max(2, gw * 0.8 / n);
      opts.categories.forEach(function (c, gi) {
        var x0 = f.left + gi * gw + gw * 0.1;
        text(f.svg, f.left + (gi + 0.5) * gw, f.bottom + 14, c, {'text-anchor': 'middle'});
        opts.series.forEach(function (s, si) {
          var v = s.values[gi];
          if (!isFinite(v)) return;
          var r = svgEl('rect', {x: x0 + si * bw, y: y(v), width: bw - 1,
                                 height: Math.max(0.5, f.bottom - y(v)), fill: s.color}, f.svg);
          var tip = svgEl('title', {}, r);
          tip.textContent = s.name + ', ' + c + ': ' + v.toFixed(3);
          marks += 1;
        });
      });
    }
    legend(f);
    f.div.setAttribute('data-marks', String(marks));
    return f;
  }

  // opts: {name, title, series: [{name, color, points: [[x, y]], dash}], xLabel, yLabel,
  //        xMin, xMax, yMin, yMax, xTicks: optional [[x, label]], width, height}.
  function lines(container, opts) {
    var f = frame(container, opts.name, opts.title, opts.width || 520, opts.height || 300,
                  opts.series);
    var xs = [], ys = [];
    opts.series.forEach(function (s) {
      s.points.forEach(function (p) {
        if (isFinite(p[0]) && isFinite(p[1])) { xs.push(p[0]); ys.push(p[1]); }
      });
    });
    var marks = 0;
    if (!xs.length) {
      emptyNote(f, 'no data');
    } else {
      var xMin = opts.xMin !== undefined ? opts.xMin : Math.min.apply(null, xs);
      var xMax = opts.xMax !== undefined ? opts.xMax : Math.max.apply(null, xs);
      if (!(xMax > xMin)) { xMin -= 0.5; xMax += 0.5; }
      var yMin = opts.yMin !== undefined ? opts.yMin : Math.min(0, Math.min.apply(null, ys));
      var yMax = opts.yMax !== undefined ? opts.yMax : Math.max.apply(null, ys) * 1.08;
      if (!(yMax > yMin)) yMax = yMin + 1;
      var y = yAxis(f, yMin, yMax, opts.yLabel);
      var x = function (v) { return f.left + (v - xMin) / (xMax - xMin) * (f.right - f.left); };
      var axis = svgEl('g', {'class': 'axis'}, f.svg);
      (opts.xTicks || ticks(xMin, xMax, 6).map(function (v) { return [v, fmt(v)]; }))
          .forEach(function (t) {
            svgEl('line', {x1: x(t[0]), x2: x(t[0]), y1: f.bottom, y2: f.bottom + 4}, axis);
            text(axis, x(t[0]), f.bottom + 15, t[1], {'text-anchor': 'middle'});
          });
      text(axis, (f.left + f.right) / 2, f.bottom + 30, opts.xLabel, {'text-anchor': 'middle'});
      opts.series.forEach(function (s) {
        var d = '';
        s.points.forEach(function (p, i) {
          if (!isFinite(p[0]) || !isFinite(p[1])) return;
          var px = x(Math.min(Math.max(p[0], xMin), xMax)).toFixed(1);
          var py = y(Math.min(Math.max(p[1], yMin), yMax)).toFixed(1);
          d += (d ? 'L' : 'M') + px + ',' + py;
          if (s.markers) svgEl('circle', {cx: px, cy: py, r: 2.5, fill: s.color}, f.svg);
          return i;
        });
        if (!d) return;
        var path = svgEl('path', {d: d, fill: 'none', stroke: s.color, 'stroke-width': 1.8,
                                  'stroke-dasharray': s.dash || ''}, f.svg);
        svgEl('title', {}, path).textContent = s.name;
        marks += 1;
      });
    }
    legend(f);
    f.div.setAttribute('data-marks', String(marks));
    return f;
  }

  // Viridis, sampled at 9 stops; t in [0, 1] -> [r, g, b] in 0..255.
  var VIRIDIS = [[68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
                 [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37]];
  function colormap(t) {
    if (!isFinite(t)) t = 0;
    t = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
    var i = Math.min(VIRIDIS.length - 2, Math.floor(t)), u = t - i;
    var a = VIRIDIS[i], b = VIRIDIS[i + 1];
    return [a[0] + (b[0] - a[0]) * u, a[1] + (b[1] - a[1]) * u, a[2] + (b[2] - a[2]) * u];
  }
  function css(rgb) {
    return 'rgb(' + Math.round(rgb[0]) + ',' + Math.round(rgb[1]) + ',' + Math.round(rgb[2]) + ')';
  }

  // One board face: its squares and every marker corner coloured by value / scaleMax.
  // board: {name, width_mm, height_mm, squares: [sx, sy], square_mm, labels, x_mm, y_mm};
  // values: label -> {rmse_mm, pairs}.
  function cornerMap(container, opts) {
    var board = opts.board, pad = 10, width = opts.width || 460;
    var s = (width - 2 * pad) / board.width_mm;
    var height = board.height_mm * s + 2 * pad + 44;
    var f = frame(container, opts.name, opts.title, width, height);
    var g = svgEl('g', {}, f.svg);
    svgEl('rect', {x: pad, y: pad, width: board.width_mm * s, height: board.height_mm * s,
                   fill: '#fafafa', stroke: '#99a'}, g);
    var sx = board.squares ? board.squares[0] : 0, sy = board.squares ? board.squares[1] : 0;
    for (var ix = 0; ix < sx; ix++) {
      for (var iy = 0; iy < sy; iy++) {
        if ((ix + iy) % 2 === 0) {
          svgEl('rect', {x: pad + ix * board.square_mm * s, y: pad + iy * board.square_mm * s,
                         width: board.square_mm * s, height: board.square_mm * s,
                         fill: '#e6e8ec'}, g);
        }
      }
    }
    var marks = 0, lo = opts.scaleMin || 0;
    var r = Math.max(2, Math.min(5, board.square_mm * s * 0.16));
    board.labels.forEach(function (label, i) {
      var cx = pad + board.x_mm[i] * s, cy = pad + board.y_mm[i] * s;
      var v = opts.values[label];
      var c;
      if (v && v.pairs > 0) {
        c = svgEl('circle', {cx: cx, cy: cy, r: r, stroke: 'none',
                             fill: css(colormap((v.rmse_mm - lo) / (opts.scaleMax - lo)))}, g);
        svgEl('title', {}, c).textContent = 'label ' + label + ': RMSE ' + v.rmse_mm.toFixed(2) +
                                            ' mm over ' + v.pairs + ' pairs';
        marks += 1;
      } else {
        c = svgEl('circle', {cx: cx, cy: cy, r: r * 0.8, fill: 'none', stroke: '#a0a7b2'}, g);
        svgEl('title', {}, c).textContent = 'label ' + label + ': never paired';
      }
    });
    // Colour ramp.
    var y0 = pad + board.height_mm * s + 10;
    var ramp = svgEl('g', {}, f.svg);
    for (var k = 0; k < 40; k++) {
      svgEl('rect', {x: pad + k * 5, y: y0, width: 5, height: 10, fill: css(colormap(k / 39))},
            ramp);
    }
    text(ramp, pad, y0 + 24, lo.toFixed(2));
    text(ramp, pad + 200, y0 + 24, opts.scaleMax.toFixed(2), {'text-anchor': 'middle'});
    text(ramp, pad + 240, y0 + 9, 'mm RMSE (5th to 95th pct.)');
    f.div.setAttribute('data-marks', String(marks));
    return f;
  }

  return {bars: bars, lines: lines, cornerMap: cornerMap, colormap: colormap, css: css,
          palette: PALETTE, fmt: fmt};
})();

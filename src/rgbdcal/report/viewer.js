// rgbdcal report: the 3-D viewer of the fused clouds (three.js from Debian's libjs-three, embedded
// at report time). Each cloud is embedded as base64: x y z as uint16 over the cloud's bounding box,
// r g b, the view index, and optionally the displacement from the truth's placement (uint16,
// 0.01 mm). The page's body gets data-viewer="drawn" once a frame is on the canvas.
var RgbdcalViewer = (function () {
  'use strict';
  var C = RgbdcalCharts;

  function decode(id) {
    var text = document.getElementById(id).textContent.replace(/\s+/g, '');
    var raw = atob(text);
    var bytes = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return bytes;
  }

  function option(select, value, label, disabled) {
    var o = document.createElement('option');
    o.value = value;
    o.textContent = label;
    o.disabled = !!disabled;
    select.appendChild(o);
    return o;
  }

  function labelled(parent, title, element) {
    var label = document.createElement('label');
    label.textContent = title;
    label.appendChild(element);
    parent.appendChild(label);
    return element;
  }

  function init(D, noteError) {
    var root = document.getElementById('viewer');
    var bar = document.getElementById('viewer-controls');
    var status = function (s) { document.body.setAttribute('data-viewer', s); };
    if (typeof THREE === 'undefined') { status('unavailable: no three.js'); return; }
    if (!D.clouds || !D.clouds.length) {
      var p = document.createElement('p');
      p.className = 'warn';
      p.textContent = 'No fused clouds beside results.json (clouds/<dataset>_<method>.ply, as ' +
                      'rgbdcal demo writes them; rgbdcal fuse writes one).';
      root.appendChild(p);
      status('unavailable: no clouds');
      return;
    }
    var renderer;
    try {
      renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
    } catch (e) {
      var w = document.createElement('p');
      w.className = 'warn';
      w.textContent = 'WebGL is not available in this browser: ' + e.message;
      root.appendChild(w);
      status('unavailable: no WebGL');
      return;
    }
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setClearColor(0x10141b, 1);
    root.appendChild(renderer.domElement);
    var info = document.createElement('div');
    info.className = 'info';
    root.appendChild(info);
    var legend = document.createElement('div');
    legend.className = 'legend';
    root.appendChild(legend);

    var scene = new THREE.Scene();
    var camera = new THREE.PerspectiveCamera(50, 1, 0.01, 100);
    camera.up.set(0, 0, 1);
    var controls = new THREE.OrbitControls(camera, renderer.domElement);
    var points = null, frusta = null, labels = [], loaded = {};
    var state = {cloud: 0, mode: 'rgb', size: 2};

    // Colours of the views by camera id (the same palette as the charts' methods, shifted).
    function viewColour(cloud, v) {
      var view = cloud.views[v];
      var id = view && view.camera !== undefined ? view.camera : v;
      var hex = C.palette[(id + 3) % C.palette.length];
      return [parseInt(hex.substr(1, 2), 16), parseInt(hex.substr(3, 2), 16),
              parseInt(hex.substr(5, 2), 16)];
    }

    // The per-camera RMSE of this method (pooled over sets, filters on when present).
    function cameraRmse(cloud) {
      var ds = D.datasets.filter(function (d) { return d.dataset === cloud.dataset; })[0];
      var refs = {}, rows = ds ? ds.statistics : [];
      rows.forEach(function (r) { refs[r.reference] = true; });
      var reference = refs.truth ? 'truth' : 'paper';
      var filters = rows.some(function (r) { return r.filters === 'on'; }) ? 'on' : 'off';
      var out = {reference: reference, filters: filters, values: {}, max: 0};
      rows.forEach(function (r) {
        if (r.camera !== undefined && r.method === cloud.method && r.reference === reference &&
            r.filters === filters) {
          out.values[r.camera] = r.rmse_mm;
          out.max = Math.max(out.max, r.rmse_mm);
        }
      });
      return out;
    }

    function load(i) {
      if (loaded[i]) return loaded[i];
      var cloud = D.clouds[i], n = cloud.points;
      var bytes = decode(cloud.blob);
      var q = new Uint16Array(bytes.buffer, 0, 3 * n);
      var xyz = new Float32Array(3 * n);
      for (var k = 0; k < n; k++) {
        for (var a = 0; a < 3; a++) xyz[3 * k + a] = cloud.min[a] + q[3 * k + a] * cloud.scale[a];
      }
      var entry = {
        cloud: cloud, xyz: xyz,
        rgb: new Uint8Array(bytes.buffer, 6 * n, 3 * n),
        view: new Uint8Array(bytes.buffer, 9 * n, n),
        error: cloud.has_error ? new Uint16Array(bytes.buffer, 10 * n, n) : null
      };
      loaded[i] = entry;
      return entry;
    }

    function colours(entry, mode) {
      var cloud = entry.cloud, n = cloud.points, out = new Uint8Array(3 * n), k, c;
      legend.innerHTML = '';
      if (mode === 'rgb') {
        out.set(entry.rgb);
        legend.style.display = 'none';
        return out;
      }
      legend.style.display = '';
      if (mode === 'view') {
        var table = cloud.views.map(function (v, i) { return viewColour(cloud, i); });
        for (k = 0; k < n; k++) {
          c = table[entry.view[k]] || [200, 200, 200];
          out[3 * k] = c[0]; out[3 * k + 1] = c[1]; out[3 * k + 2] = c[2];
        }
        cloud.views.forEach(function (v, i) {
          var row = document.createElement('div');
          row.innerHTML = '<span style="display:inline-block;width:10px;height:10px;' +
                          'background:' + C.css(table[i]) + '"></span> ';
          row.appendChild(document.createTextNode(
              (v.camera !== undefined ? 'cam ' + v.camera + ' ' : '') + v.name));
          legend.appendChild(row);
        });
        return out;
      }
      var max, values, title;
      if (mode === 'error') {
        max = Math.max(0.5, cloud.error_p95_mm || 1);
        title = 'displacement from the truth\'s placement (mm)';
      } else {
        values = cameraRmse(cloud);
        max = Math.max(0.5, values.max);
        title = 'view\'s RMSE vs ' + values.reference + ' reference (mm)';
      }
      for (k = 0; k < n; k++) {
        var v;
        if (mode === 'error') {
          v = entry.error[k] / 100;
        } else {
          var view = cloud.views[entry.view[k]];
          v = view ? values.values[view.camera] : NaN;
        }
        c = isFinite(v) ? C.colormap(v / max) : [120, 120, 120];
        out[3 * k] = c[0]; out[3 * k + 1] = c[1]; out[3 * k + 2] = c[2];
      }
      var stops = [];
      for (var s = 0; s <= 8; s++) stops.push(C.css(C.colormap(s / 8)));
      legend.innerHTML = '<div></div><div class=ramp style="background:linear-gradient(to right,' +
                         stops.join(',') + ')"></div><div><span>0</span>' +
                         '<span style="float:right">' + max.toFixed(2) + '</span></div>';
      legend.firstChild.textContent = title;
      return out;
    }

    function frustum(cam, colour) {
      var d = 0.12, w = d * Math.tan(32.5 * Math.PI / 180), h = w * 9 / 16;
      var local = [[0, 0, 0], [-w, -h, d], [w, -h, d], [w, h, d], [-w, h, d],
                   [-0.4 * w, -h, d], [0, -1.6 * h, d], [0.4 * w, -h, d]];
      var edges = [[0, 1], [0, 2], [0, 3], [0, 4], [1, 2], [2, 3], [3, 4], [4, 1], [5, 6], [6, 7]];
      var pose = new THREE.Matrix4().compose(
          new THREE.Vector3(cam.t[0], cam.t[1], cam.t[2]),
          new THREE.Quaternion(cam.q[0], cam.q[1], cam.q[2], cam.q[3]), new THREE.Vector3(1, 1, 1));
      var world = local.map(function (p) {
        return new THREE.Vector3(p[0], p[1], p[2]).applyMatrix4(pose);
      });
      var array = new Float32Array(edges.length * 6);
      edges.forEach(function (e, i) {
        array.set([world[e[0]].x, world[e[0]].y, world[e[0]].z,
                   world[e[1]].x, world[e[1]].y, world[e[1]].z], 6 * i);
      });
      var geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position', new THREE.BufferAttribute(array, 3));
      var colourHex = (colour[0] << 16) | (colour[1] << 8) | colour[2];
      var lines = new THREE.LineSegments(geometry,
                                         new THREE.LineBasicMaterial({color: colourHex}));
      return {object: lines, apex: world[0]};
    }

    function show(i) {
      var entry = load(i), cloud = entry.cloud;
      if (points) { scene.remove(points); points.geometry.dispose(); }
      if (frusta) scene.remove(frusta);
      labels.forEach(function (l) { root.removeChild(l.div); });
      labels = [];
      var geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position', new THREE.BufferAttribute(entry.xyz, 3));
      geometry.setAttribute('color', new THREE.BufferAttribute(colours(entry, state.mode), 3, true));
      points = new THREE.Points(geometry, new THREE.PointsMaterial(
          {size: state.size, sizeAttenuation: false, vertexColors: THREE.VertexColors}));
      scene.add(points);
      frusta = new THREE.Group();
      var byCamera = {};
      cloud.views.forEach(function (v, vi) { if (v.camera !== undefined) byCamera[v.camera] = vi; });
      cloud.cameras.forEach(function (cam) {
        var colour = viewColour(cloud, byCamera[cam.camera] !== undefined ? byCamera[cam.camera]
                                                                          : cam.camera);
        var f = frustum(cam, colour);
        frusta.add(f.object);
        var div = document.createElement('div');
        div.className = 'label';
        div.textContent = 'cam ' + cam.camera;
        root.appendChild(div);
        labels.push({div: div, at: f.apex});
      });
      scene.add(frusta);
      info.textContent = cloud.dataset + ' \u00b7 ' + cloud.method + ': ' +
                         cloud.points.toLocaleString('en') + ' of ' +
                         cloud.points_in_file.toLocaleString('en') + ' points (' + cloud.file +
                         '), ' + cloud.cameras.length + ' cameras';
      document.body.setAttribute('data-viewer-points', String(cloud.points));
      document.body.setAttribute('data-viewer-colour', state.mode);
    }

    // Frames the cloud (its 2nd to 98th percentile box, so stray points do not shrink it), seen
    // from the side of the first camera and from above; the wheel zooms out to all the cameras.
    function fit() {
      var entry = load(state.cloud), cloud = entry.cloud, n = cloud.points;
      var lo = new THREE.Vector3(), hi = new THREE.Vector3();
      var step = Math.max(1, Math.floor(n / 20000));
      for (var a = 0; a < 3; a++) {
        var values = [];
        for (var k = 0; k < n; k += step) values.push(entry.xyz[3 * k + a]);
        values.sort(function (x, y) { return x - y; });
        lo.setComponent(a, values.length ? values[Math.floor(0.02 * (values.length - 1))] : 0);
        hi.setComponent(a, values.length ? values[Math.floor(0.98 * (values.length - 1))] : 0);
      }
      var centre = lo.clone().add(hi).multiplyScalar(0.5);
      var radius = Math.max(0.1, hi.clone().sub(lo).length() / 2);
      var dir = new THREE.Vector3(1, -1, 0);
      if (cloud.cameras.length) {
        var c = cloud.cameras[0];
        dir.set(c.t[0], c.t[1], c.t[2]).sub(centre);
        dir.z = 0;
        if (dir.lengthSq() < 1e-12) dir.set(1, -1, 0);
      }
      dir.normalize();
      dir.z = 0.6;  // about 30 deg above the horizon
      dir.normalize();
      var distance = 1.6 * radius / Math.sin(camera.fov * Math.PI / 360);
      camera.position.copy(centre).add(dir.multiplyScalar(distance));
      camera.near = distance / 1000;
      camera.far = distance * 50;
      camera.updateProjectionMatrix();
      controls.target.copy(centre);
      controls.update();
    }

    function resize() {
      var width = root.clientWidth, height = root.clientHeight;
      renderer.setSize(width, height);
      camera.aspect = width / Math.max(1, height);
      camera.updateProjectionMatrix();
    }

    function render() {
      renderer.render(scene, camera);
      var width = root.clientWidth, height = root.clientHeight;
      labels.forEach(function (l) {
        var p = l.at.clone().project(camera);
        var visible = p.z < 1 && Math.abs(p.x) < 1.1 && Math.abs(p.y) < 1.1;
        l.div.style.display = visible ? '' : 'none';
        l.div.style.left = ((p.x + 1) / 2 * width + 4) + 'px';
        l.div.style.top = ((1 - p.y) / 2 * height - 16) + 'px';
      });
    }

    // Controls.
    var cloudSelect = labelled(bar, '3-D cloud', document.createElement('select'));
    D.clouds.forEach(function (c, i) { option(cloudSelect, i, c.dataset + ' \u00b7 ' + c.method); });
    var modeSelect = labelled(bar, 'colour', document.createElement('select'));
    option(modeSelect, 'rgb', 'colour image');
    option(modeSelect, 'view', 'by view');
    var errorOption = option(modeSelect, 'error', 'by error vs truth (per point)');
    option(modeSelect, 'camera', 'by the view\'s RMSE');
    var size = document.createElement('input');
    size.type = 'range'; size.min = 1; size.max = 6; size.step = 0.5; size.value = state.size;
    labelled(bar, 'point size', size);
    var reset = document.createElement('button');
    reset.textContent = 'reset view';
    bar.appendChild(reset);

    function refreshOptions() {
      errorOption.disabled = !D.clouds[state.cloud].has_error;
      if (errorOption.disabled && state.mode === 'error') state.mode = 'rgb';
      modeSelect.value = state.mode;
    }
    cloudSelect.addEventListener('change', function () {
      state.cloud = Number(cloudSelect.value);
      refreshOptions();
      guarded(function () { show(state.cloud); render(); });
    });
    modeSelect.addEventListener('change', function () {
      state.mode = modeSelect.value;
      guarded(function () {
        var entry = load(state.cloud);
        points.geometry.setAttribute('color',
                                     new THREE.BufferAttribute(colours(entry, state.mode), 3, true));
        document.body.setAttribute('data-viewer-colour', state.mode);
        render();
      });
    });
    size.addEventListener('input', function () {
      state.size = Number(size.value);
      points.material.size = state.size;
      render();
    });
    reset.addEventListener('click', function () { fit(); render(); });
    controls.addEventListener('change', render);
    window.addEventListener('resize', function () { resize(); render(); });

    function guarded(f) {
      try { f(); } catch (e) { noteError('viewer: ' + e.message); }
    }

    // The page's address may choose the first view: report.html#cloud=2&colour=error.
    (location.hash || '').replace(/^#/, '').split('&').forEach(function (pair) {
      var kv = pair.split('=');
      if (kv[0] === 'cloud' && Number(kv[1]) >= 0 && Number(kv[1]) < D.clouds.length) {
        state.cloud = Number(kv[1]);
      }
      if (kv[0] === 'colour' && ['rgb', 'view', 'error', 'camera'].indexOf(kv[1]) >= 0) {
        state.mode = kv[1];
      }
    });
    cloudSelect.value = state.cloud;
    refreshOptions();
    resize();
    show(state.cloud);
    fit();
    render();
    status('drawn');
  }

  return {init: init};
})();

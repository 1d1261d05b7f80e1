// The inspection report's page: a 3D view (three.js), the timeline, the
// frame details, the coverage map and the marks, all from data.js
// (window.ANCHORLOC_REPORT). Opened with #selftest, it checks itself and
// writes the result as JSON into <pre id="selftest">.
(function () {
  'use strict';
  const R = window.ANCHORLOC_REPORT;
  const $ = (id) => document.getElementById(id);
  const BACKGROUND = 0xf7f7f7;

  function percent(x) { return (100 * x).toFixed(1) + '%'; }
  function escapeHtml(text) {
    return String(text).replace(/[&<>"']/g, (c) => ({
      '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;'
    }[c]));
  }

  // ---- Summary -----------------------------------------------------------
  const howCounts = {};
  R.frames.forEach((f) => {
    const key = f.registered ? f.how : 'failed';
    howCounts[key] = (howCounts[key] || 0) + 1;
  });
  $('paths').textContent = 'registered: ' + R.input_path + ' | reference: ' + R.reference_path +
      ' | ' + R.created;
  $('summary').textContent = R.num_registered + ' of ' + R.num_frames + ' frames registered (' +
      Object.keys(howCounts).map((k) => k + ' ' + howCounts[k]).join(', ') + '); coverage ' +
      percent(R.coverage.fraction) + ' of ' + R.coverage.num_patches + ' surface patches; ' +
      R.marks.length + ' marked spots';
  if (R.warnings.length > 0) {
    $('warnings').innerHTML = '<b>' + R.warnings.length + ' warnings</b><br>' +
        R.warnings.slice(0, 20).map(escapeHtml).join('<br>') +
        (R.warnings.length > 20 ? '<br>...' : '');
  }

  // ---- 3D view -----------------------------------------------------------
  const container = $('view3d');
  const renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  renderer.setPixelRatio(1);
  renderer.setSize(container.clientWidth, container.clientHeight);
  container.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(BACKGROUND);

  // The scene's extent: reference points and frame centres.
  // The 2nd to 98th percentile on each axis: stray points do not shrink the view.
  const xyz = R.points.xyz;
  const box = new THREE.Box3();
  const centers = R.frames.filter((f) => f.c).map((f) => f.c);
  const low = [], high = [];
  for (let axis = 0; axis < 3; ++axis) {
    const values = [];
    for (let i = axis; i < xyz.length; i += 3) values.push(xyz[i]);
    centers.forEach((c) => values.push(c[axis]));
    values.sort((a, b) => a - b);
    low.push(values.length ? values[Math.floor(0.02 * (values.length - 1))] : 0);
    high.push(values.length ? values[Math.ceil(0.98 * (values.length - 1))] : 0);
  }
  box.set(new THREE.Vector3(low[0], low[1], low[2]), new THREE.Vector3(high[0], high[1], high[2]));
  const center = box.getCenter(new THREE.Vector3());
  const size = Math.max(box.getSize(new THREE.Vector3()).length(), 1e-6);
  const glyph = size / 80;  // a camera's drawn size

  const camera = new THREE.PerspectiveCamera(50, container.clientWidth / container.clientHeight,
                                             size / 1000, size * 20);
  // Look from above the mean viewing direction's opposite: onto the side the frames see.
  const meanView = new THREE.Vector3();
  R.frames.forEach((f) => { if (f.d) meanView.add(new THREE.Vector3(f.d[0], f.d[1], f.d[2])); });
  if (meanView.length() < 1e-9) meanView.set(0, 0, -1);
  meanView.normalize();
  camera.position.copy(center).addScaledVector(meanView, -0.8 * size);
  const meanUp = new THREE.Vector3();
  R.frames.forEach((f) => { if (f.u) meanUp.add(new THREE.Vector3(f.u[0], f.u[1], f.u[2])); });
  if (meanUp.length() > 1e-9) camera.up.copy(meanUp.normalize());
  camera.lookAt(center);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.copy(center);
  controls.update();

  function pointsObject(positions, colors, pointSize) {
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
    geometry.setAttribute('color', new THREE.Float32BufferAttribute(colors, 3));
    const material = new THREE.PointsMaterial({size: pointSize, vertexColors: THREE.VertexColors});
    return new THREE.Points(geometry, material);
  }

  const rgb = R.points.rgb.map((c) => c / 255);
  const referencePoints = pointsObject(xyz, rgb, size / 300);
  scene.add(referencePoints);
  const referenceCameras = pointsObject(
      [].concat.apply([], R.reference_cameras.map((c) => c.c)),
      [].concat.apply([], R.reference_cameras.map(() => [0.45, 0.6, 0.9])), size / 250);
  scene.add(referenceCameras);

  // Frame colours: by inliers (viridis-like ramp to the 95th percentile), by
  // reprojection error (green to red at 2 px), or by how.
  const registered = [];
  R.frames.forEach((f, i) => { if (f.c) registered.push(i); });
  const sortedInliers = registered.map((i) => R.frames[i].inliers).sort((a, b) => a - b);
  const inlierScale = Math.max(1, sortedInliers[Math.floor(0.95 * (sortedInliers.length - 1))] || 1);
  function ramp(t) {
    t = Math.min(1, Math.max(0, t));
    const stops = [[0.27, 0.0, 0.33], [0.23, 0.32, 0.55], [0.13, 0.57, 0.55], [0.37, 0.79, 0.38], [0.99, 0.91, 0.14]];
    const x = t * (stops.length - 1);
    const k = Math.min(stops.length - 2, Math.floor(x));
    const w = x - k;
    return stops[k].map((v, c) => v * (1 - w) + stops[k + 1][c] * w);
  }
  function frameColor(f, by) {
    if (by === 'error') return ramp(1 - Math.min(1, f.error_px / 2));
    if (by === 'track') {
      // Tracked from an anchor (or confirmed by one): blue; from a relocalised
      // frame no anchor confirmed (maybe a repeated part): orange.
      return f.track === 'unconfirmed' ? [1.0, 0.5, 0.05] : [0.12, 0.47, 0.71];
    }
    if (by === 'how') {
      const c = new THREE.Color(f.color);
      return [c.r, c.g, c.b];
    }
    return ramp(f.inliers / inlierScale);
  }

  const frameCenters = [];
  registered.forEach((i) => frameCenters.push(R.frames[i].c[0], R.frames[i].c[1], R.frames[i].c[2]));
  const framePoints = pointsObject(frameCenters, new Array(frameCenters.length).fill(0), size / 200);
  scene.add(framePoints);
  // Each frame as a small frustum, and the path between consecutive frames.
  const frustumPositions = [];
  registered.forEach((i) => {
    const f = R.frames[i];
    const c = new THREE.Vector3(f.c[0], f.c[1], f.c[2]);
    const d = new THREE.Vector3(f.d[0], f.d[1], f.d[2]);
    const u = new THREE.Vector3(f.u[0], f.u[1], f.u[2]);
    const r = new THREE.Vector3().crossVectors(d, u);
    const corners = [[1, 1], [1, -1], [-1, -1], [-1, 1]].map(([a, b]) =>
        c.clone().addScaledVector(d, glyph).addScaledVector(r, 0.6 * glyph * a).addScaledVector(u, 0.45 * glyph * b));
    corners.forEach((p, k) => {
      frustumPositions.push(c.x, c.y, c.z, p.x, p.y, p.z);
      const q = corners[(k + 1) % 4];
      frustumPositions.push(p.x, p.y, p.z, q.x, q.y, q.z);
    });
  });
  const frustumGeometry = new THREE.BufferGeometry();
  frustumGeometry.setAttribute('position', new THREE.Float32BufferAttribute(frustumPositions, 3));
  frustumGeometry.setAttribute('color', new THREE.Float32BufferAttribute(new Array(frustumPositions.length).fill(0), 3));
  const frusta = new THREE.LineSegments(frustumGeometry, new THREE.LineBasicMaterial({vertexColors: THREE.VertexColors}));
  scene.add(frusta);
  const pathPositions = [];
  for (let k = 1; k < registered.length; ++k) {
    const a = R.frames[registered[k - 1]].c;
    const b = R.frames[registered[k]].c;
    pathPositions.push(a[0], a[1], a[2], b[0], b[1], b[2]);
  }
  const pathGeometry = new THREE.BufferGeometry();
  pathGeometry.setAttribute('position', new THREE.Float32BufferAttribute(pathPositions, 3));
  scene.add(new THREE.LineSegments(pathGeometry, new THREE.LineBasicMaterial({color: 0x555555})));

  function colorFrames() {
    const by = $('color-by').value;
    const pointColors = framePoints.geometry.attributes.color;
    const lineColors = frusta.geometry.attributes.color;
    registered.forEach((i, k) => {
      const c = frameColor(R.frames[i], by);
      pointColors.setXYZ(k, c[0], c[1], c[2]);
      for (let v = 0; v < 16; ++v) lineColors.setXYZ(16 * k + v, c[0], c[1], c[2]);
    });
    pointColors.needsUpdate = true;
    lineColors.needsUpdate = true;
    $('colorbar').textContent = by === 'inliers' ? '(purple 0 to yellow ' + inlierScale + ' inliers)'
        : by === 'error' ? '(yellow 0 px to purple 2 px or more)'
        : by === 'track' ? '(blue: tracked from an anchor; orange: unconfirmed, maybe a repeated part)'
        : '(colours as the timeline)';
  }
  colorFrames();
  $('color-by').addEventListener('change', () => { colorFrames(); render(); });

  const markMeshes = new THREE.Group();
  R.marks.forEach((m) => {
    const sphere = new THREE.Mesh(new THREE.SphereGeometry(size / 250, 12, 8),
                                  new THREE.MeshBasicMaterial({color: 0xd50000}));
    sphere.position.set(m.xyz[0], m.xyz[1], m.xyz[2]);
    markMeshes.add(sphere);
  });
  scene.add(markMeshes);
  const selection = new THREE.Mesh(new THREE.SphereGeometry(size / 150, 16, 12),
                                   new THREE.MeshBasicMaterial({color: 0xff6d00, wireframe: true}));
  selection.visible = false;
  scene.add(selection);

  [['show-points', referencePoints], ['show-reference', referenceCameras], ['show-marks', markMeshes]]
      .forEach(([id, object]) => $(id).addEventListener('change', (e) => {
        object.visible = e.target.checked;
        render();
      }));

  function render() { renderer.render(scene, camera); }
  controls.addEventListener('change', render);
  window.addEventListener('resize', () => {
    renderer.setSize(container.clientWidth, container.clientHeight);
    camera.aspect = container.clientWidth / container.clientHeight;
    camera.updateProjectionMatrix();
    render();
  });

  // Picking a frame: the registered camera nearest the clicked ray.
  const raycaster = new THREE.Raycaster();
  raycaster.params.Points.threshold = glyph;
  function pickAt(clientX, clientY) {
    const rect = renderer.domElement.getBoundingClientRect();
    const mouse = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1,
                                    -((clientY - rect.top) / rect.height) * 2 + 1);
    raycaster.setFromCamera(mouse, camera);
    const hits = raycaster.intersectObject(framePoints);
    if (hits.length === 0) return -1;
    hits.sort((a, b) => a.distanceToRay - b.distanceToRay);
    return registered[hits[0].index];
  }
  // Where a frame's camera is drawn, in client pixels.
  function projectFrame(i) {
    const f = R.frames[i];
    const p = new THREE.Vector3(f.c[0], f.c[1], f.c[2]).project(camera);
    const rect = renderer.domElement.getBoundingClientRect();
    return {x: rect.left + (p.x + 1) / 2 * rect.width, y: rect.top + (1 - p.y) / 2 * rect.height};
  }
  let pressed = null;
  renderer.domElement.addEventListener('pointerdown', (e) => { pressed = [e.clientX, e.clientY]; });
  renderer.domElement.addEventListener('pointerup', (e) => {
    if (pressed && Math.hypot(e.clientX - pressed[0], e.clientY - pressed[1]) < 4) {
      const i = pickAt(e.clientX, e.clientY);
      if (i >= 0) selectFrame(i);
    }
    pressed = null;
  });

  // ---- Frame details -----------------------------------------------------
  let selected = -1;
  function figure(thumb, caption) {
    const image = thumb ? '<img src="' + escapeHtml(thumb) + '" alt="">' : '<div>(no image)</div>';
    return '<figure>' + image + '<figcaption>' + caption + '</figcaption></figure>';
  }
  function selectFrame(i) {
    selected = i;
    const f = R.frames[i];
    $('frame-title').textContent = (i + 1) + ': ' + f.name;
    const track = (f.track ? ', ' + escapeHtml(f.track) : '') +
        (f.state ? ', ' + escapeHtml(f.state) + ', confidence ' + f.confidence.toFixed(2) : '') +
        (f.rival_ratio !== undefined
            ? ', another place fits with ' + f.rival_ratio.toFixed(2) + ' of its support'
            : '');
    // An anchor's pose is anchor_register's: the log holds no matches for it.
    const counts = f.how === 'anchor' && f.matches === 0
        ? 'placed by anchor_register'
        : f.inliers + ' inliers of ' + f.matches + ' matches, ' + f.error_px.toFixed(2) + ' px';
    $('frame-info').innerHTML = f.registered
        ? 'registered (' + escapeHtml(f.how) + track + '), ' + counts
        : '<span style="color:#d62728">not registered</span>';
    let html = figure(f.thumb, 'this frame');
    (f.views || []).forEach((v) => {
      html += figure(v.thumb, escapeHtml(v.name) + '<br>' + v.shared + ' shared points');
    });
    $('frame-thumbs').innerHTML = html;
    if (f.c) {
      selection.position.set(f.c[0], f.c[1], f.c[2]);
      selection.visible = true;
    } else {
      selection.visible = false;
    }
    drawTimeline();
    render();
  }
  function selectMark(k) {
    const m = R.marks[k];
    selected = -1;
    $('frame-title').textContent = 'Mark ' + m.label;
    $('frame-info').textContent = 'at (' + m.xyz.map((v) => v.toFixed(2)).join(', ') + '), sigma ' +
        m.sigma.toFixed(2) + '; best reference views:';
    let html = '';
    m.frames.forEach((f) => {
      const frame = R.frames.find((g) => g.name === f.name);
      html += figure(frame && frame.thumb, 'marked in ' + escapeHtml(f.name) + ' at (' +
                     f.x.toFixed(1) + ', ' + f.y.toFixed(1) + ')');
    });
    m.views.forEach((v) => {
      html += figure(v.thumb, escapeHtml(v.name) + '<br>at (' + v.u.toFixed(1) + ', ' +
                     v.v.toFixed(1) + '), ' + v.angle_deg.toFixed(0) + ' deg');
    });
    $('frame-thumbs').innerHTML = html;
    selection.position.set(m.xyz[0], m.xyz[1], m.xyz[2]);
    selection.visible = true;
    drawTimeline();
    render();
  }

  // ---- Timeline ----------------------------------------------------------
  const timeline = $('timeline');
  function drawTimeline() {
    timeline.width = timeline.clientWidth;
    timeline.height = timeline.clientHeight;
    const ctx = timeline.getContext('2d');
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, timeline.width, timeline.height);
    const cell = timeline.width / Math.max(1, R.frames.length);
    R.frames.forEach((f, i) => {
      ctx.fillStyle = f.color;
      ctx.fillRect(i * cell, 0, Math.max(1, cell), timeline.height);
      // Unconfirmed tracking (maybe a repeated part): an orange band on top.
      if (f.track === 'unconfirmed') {
        ctx.fillStyle = '#ff7f0e';
        ctx.fillRect(i * cell, 0, Math.max(1, cell), 8);
      }
    });
    if (selected >= 0) {
      ctx.strokeStyle = '#000';
      ctx.lineWidth = 2;
      ctx.strokeRect(selected * cell, 1, Math.max(2, cell), timeline.height - 2);
    }
  }
  function frameAtTimeline(clientX) {
    const rect = timeline.getBoundingClientRect();
    const i = Math.floor((clientX - rect.left) / rect.width * R.frames.length);
    return Math.min(R.frames.length - 1, Math.max(0, i));
  }
  timeline.addEventListener('click', (e) => selectFrame(frameAtTimeline(e.clientX)));
  timeline.addEventListener('mousemove', (e) => {
    const f = R.frames[frameAtTimeline(e.clientX)];
    timeline.title = f.name + ': ' + (f.registered ? f.how + ', ' + f.inliers + ' inliers' : 'not registered');
  });
  const legend = {};
  R.frames.forEach((f) => { legend[f.registered ? f.how : 'failed'] = f.color; });
  $('legend').innerHTML = Object.keys(legend).map((k) =>
      '<span><i style="background:' + legend[k] + '"></i>' + escapeHtml(k) + '</span>').join('') +
      (R.frames.some((f) => f.track === 'unconfirmed')
          ? '<span><i style="background:#ff7f0e; height: 4px"></i>band: unconfirmed track</span>'
          : '');

  // ---- Coverage ----------------------------------------------------------
  const coverageCanvases = [];
  function drawCoverage() {
    const maps = $('coverage-maps');
    maps.innerHTML = '';
    coverageCanvases.length = 0;
    R.coverage.panels.forEach((panel, k) => {
      const canvas = document.createElement('canvas');
      const width = Math.max(300, maps.clientWidth - 4);
      const left = 60, top = 22, bottom = 30;
      const plotWidth = width - left - 10;
      // The drawn columns: display_count from display_first (around the ring),
      // from display_u_start (CoveragePanel::DisplayUStart).
      const column = (u) => (u - panel.display_first + panel.num_u) % panel.num_u;
      const uStart = panel.display_u_start;
      const uSpan = panel.display_count * panel.u_step;
      const cellWidth = plotWidth / panel.display_count;
      const cellHeight = Math.max(3, Math.min(24, 240 / panel.num_v));
      canvas.width = width;
      canvas.height = top + bottom + cellHeight * panel.num_v;
      maps.appendChild(canvas);
      coverageCanvases.push(canvas);
      const ctx = canvas.getContext('2d');
      ctx.fillStyle = '#fff';
      ctx.fillRect(0, 0, canvas.width, canvas.height);
      ctx.fillStyle = '#eee';
      ctx.fillRect(left, top, plotWidth, cellHeight * panel.num_v);
      panel.cells.forEach(([u, v, seen]) => {
        if (column(u) >= panel.display_count) return;
        ctx.fillStyle = seen ? '#2e9e4f' : '#d32f2f';
        // v grows upwards.
        ctx.fillRect(left + column(u) * cellWidth, top + (panel.num_v - 1 - v) * cellHeight,
                     Math.max(1, cellWidth), cellHeight);
      });
      ctx.fillStyle = '#222';
      ctx.font = '13px sans-serif';
      const end = panel.name.startsWith('end');
      ctx.fillText(panel.name + (panel.wraps ? (end ? ': angle (deg) by radius' : ': angle (deg) by height') : ''), left, 15);
      ctx.font = '11px sans-serif';
      for (let t = 0; t <= 4; ++t) {
        const u = uStart + t / 4 * uSpan;
        ctx.fillText(u.toFixed(panel.wraps ? 0 : 1), left + t / 4 * plotWidth - 8, canvas.height - 12);
      }
      ctx.fillText(panel.v_min.toFixed(0), 4, top + cellHeight * panel.num_v);
      ctx.fillText((panel.v_min + panel.num_v * panel.v_step).toFixed(0), 4, top + 10);
      // Number the largest unseen areas.
      ctx.fillStyle = '#fff';
      ctx.font = 'bold 12px sans-serif';
      R.coverage.unseen.forEach((area, r) => {
        if (area.panel !== k || r >= 9) return;
        const cell = panel.cells.find((c) => c[3] === r && column(c[0]) < panel.display_count);
        if (cell) ctx.fillText(String(r + 1), left + (column(cell[0]) + 0.2) * cellWidth, top + (panel.num_v - 0.3 - cell[1]) * cellHeight);
      });
    });
  }
  $('coverage-title').textContent = 'Coverage: ' + percent(R.coverage.fraction) + ' of ' +
      R.coverage.num_patches + ' surface patches (' + R.coverage.patch_size.toFixed(2) +
      ' units a side) seen within ' + R.coverage.max_distance.toFixed(1) +
      ' units; green seen, red unseen, grey no surface';
  const unseenRows = R.coverage.unseen.slice(0, 30).map((a, r) => {
    const panel = R.coverage.panels[a.panel];
    return '<tr class="clickable" data-area="' + r + '"><td>' + (r + 1) + '</td><td class="name">' +
        escapeHtml(panel.name) + '</td><td>' + a.u[0].toFixed(1) + ' to ' + a.u[1].toFixed(1) +
        '</td><td>' + a.v[0].toFixed(1) + ' to ' + a.v[1].toFixed(1) + '</td><td>' + a.patches +
        '</td><td>' + percent(a.share) + '</td><td>' + a.centroid.map((v) => v.toFixed(1)).join(', ') +
        '</td></tr>';
  });
  $('unseen-table').innerHTML = R.coverage.unseen.length === 0 ? '<tr><td>No unseen area.</td></tr>'
      : '<tr><th>Unseen area</th><th>sheet</th><th>' + (R.coverage.map === 'ring' ? 'angle (deg)' : 'u') +
        '</th><th>' + (R.coverage.map === 'ring' ? 'height or radius' : 'v') +
        '</th><th>patches</th><th>of the part</th><th>centre</th></tr>' + unseenRows.join('');
  $('unseen-table').addEventListener('click', (e) => {
    const row = e.target.closest('tr[data-area]');
    if (!row) return;
    const c = R.coverage.unseen[Number(row.dataset.area)].centroid;
    selection.position.set(c[0], c[1], c[2]);
    selection.visible = true;
    controls.target.set(c[0], c[1], c[2]);
    controls.update();
    render();
  });

  // ---- Marks -------------------------------------------------------------
  if (R.marks.length === 0) {
    $('marks-section').hidden = true;
  } else {
    $('marks-table').innerHTML = '<tr><th>label</th><th>X</th><th>Y</th><th>Z</th><th>sigma</th>' +
        '<th>marked in</th><th>best reference views</th></tr>' + R.marks.map((m, k) =>
        '<tr class="clickable" data-mark="' + k + '"><td>' + escapeHtml(m.label) + '</td>' +
        m.xyz.map((v) => '<td>' + v.toFixed(2) + '</td>').join('') + '<td>' + m.sigma.toFixed(2) +
        '</td><td>' + m.frames.length + '</td><td class="name">' +
        m.views.map((v) => escapeHtml(v.name)).join(', ') + '</td></tr>').join('');
    $('marks-table').addEventListener('click', (e) => {
      const row = e.target.closest('tr[data-mark]');
      if (row) selectMark(Number(row.dataset.mark));
    });
  }

  drawTimeline();
  drawCoverage();
  if (registered.length > 0) selectFrame(registered[0]);
  render();
  window.addEventListener('resize', () => { drawTimeline(); drawCoverage(); });

  // ---- Self-test (#selftest) ----------------------------------------------
  // Pixels of a 2D canvas that differ from white.
  function inkedPixels(canvas) {
    const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
    let n = 0;
    for (let i = 0; i < data.length; i += 4) if (data[i] < 250 || data[i + 1] < 250 || data[i + 2] < 250) ++n;
    return n;
  }
  function imagesLoaded(element) {
    const images = Array.from(element.querySelectorAll('img'));
    return Promise.all(images.map((image) => image.complete ? Promise.resolve()
        : new Promise((resolve) => { image.onload = resolve; image.onerror = resolve; })))
        .then(() => images.map((image) => image.naturalWidth));
  }
  function selfTest() {
    const result = {checks: {}};
    render();
    const gl = renderer.getContext();
    const width = gl.drawingBufferWidth, height = gl.drawingBufferHeight;
    const pixels = new Uint8Array(width * height * 4);
    gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
    const bg = new THREE.Color(BACKGROUND);
    const background = [bg.r, bg.g, bg.b].map((c) => Math.round(c * 255));
    let drawn = 0;
    for (let i = 0; i < pixels.length; i += 4) {
      if (Math.abs(pixels[i] - background[0]) + Math.abs(pixels[i + 1] - background[1]) +
          Math.abs(pixels[i + 2] - background[2]) > 24) ++drawn;
    }
    result.checks.view3d_pixels = width * height;
    result.checks.view3d_drawn_pixels = drawn;
    result.checks.timeline_drawn_pixels = inkedPixels(timeline);
    result.checks.coverage_drawn_pixels = coverageCanvases.reduce((n, c) => n + inkedPixels(c), 0);
    result.checks.points_drawn = referencePoints.geometry.attributes.position.count;
    result.checks.frames_drawn = framePoints.geometry.attributes.position.count;
    result.checks.marks_drawn = markMeshes.children.length;
    result.checks.timeline_cells = R.frames.length;
    // A click on the first registered frame's timeline cell selects it.
    const first = R.frames.findIndex((f) => f.registered);
    if (first >= 0) {
      const rect = timeline.getBoundingClientRect();
      const x = rect.left + (first + 0.5) / R.frames.length * rect.width;
      timeline.dispatchEvent(new MouseEvent('click', {clientX: x, clientY: rect.top + 5, bubbles: true}));
      result.checks.timeline_click_selected = selected === first;
    }
    // A click on the last registered frame's camera in the 3D view picks a
    // frame drawn at that spot.
    if (registered.length > 0) {
      const last = registered[registered.length - 1];
      const p = projectFrame(last);
      const picked = pickAt(p.x, p.y);
      const q = picked >= 0 ? projectFrame(picked) : {x: 1e9, y: 1e9};
      result.checks.pick_offset_px = Math.hypot(q.x - p.x, q.y - p.y);
      if (picked >= 0) selectFrame(picked);
      result.checks.pick_selected = picked >= 0 && selected === picked;
    }
    return imagesLoaded($('frame-thumbs')).then((widths) => {
      result.checks.detail_images = widths.length;
      result.checks.detail_images_loaded = widths.filter((w) => w > 0).length;
      result.errors = window.REPORT_ERRORS.slice();
      $('selftest').textContent = JSON.stringify(result);
      $('selftest').hidden = false;
    });
  }
  if (window.location.hash === '#selftest') {
    selfTest().catch((error) => {
      $('selftest').textContent = JSON.stringify({errors: window.REPORT_ERRORS.concat([String(error)])});
    });
  }
})();

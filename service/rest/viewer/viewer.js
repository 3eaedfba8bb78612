// The sgalign map viewer (docs/service.md, "Map viewer"). It reads a job and its scenes through
// the REST facade of the server that serves it (GET v1/jobs/{id}, v1/jobs/{id}:wait,
// v1/scenes/{ref}?include_scene=true) and draws them with three.js:
//   mosaic            every placed scene at its pose (ScenePose.pose: scene -> origin frame)
//   register          the source moved by the transform onto the reference (side by side when
//                     the registration failed), lines between the object pairs used
//   align, overlap    source and reference side by side, lines between the assigned pairs
// each scene's points in a colour of its own (or the scan's colours), an axis-aligned box per
// object, and the job's metrics in the panel.
//
// The page reports where it is in #status: data-state is idle, loading, ready or error; when
// ready, data-points (points drawn), data-scenes (scenes drawn), data-colours (their colours,
// #rrggbb, comma-separated) and data-lines (match lines drawn) say what the map shows.
(function () {
  'use strict';

  const TOKEN_KEY = 'sgalign.token';
  const BACKGROUND = '#111418';
  // A colour a scene, in turn; none of them near the background, the boxes or the lines.
  const PALETTE = ['#e6194b', '#3cb44b', '#4363d8', '#f58231', '#911eb4', '#42d4f4',
                   '#f032e6', '#bfef45', '#469990', '#9a6324', '#808000', '#dcbeff'];
  const CONSISTENT_LINE = '#ffe119';
  const OTHER_LINE = '#a0a4a8';
  // Points drawn at most in all; larger maps keep every n-th point of each object.
  const MAX_POINTS = 4000000;
  const SCENE_REQUESTS_IN_FLIGHT = 4;
  const TERMINAL = new Set(['JOB_STATE_SUCCEEDED', 'JOB_STATE_FAILED', 'JOB_STATE_CANCELLED']);

  const $ = (id) => document.getElementById(id);
  const statusEl = $('status');

  function setStatus(state, text, data) {
    statusEl.dataset.state = state;
    statusEl.textContent = text;
    for (const key of ['points', 'scenes', 'colours', 'lines']) delete statusEl.dataset[key];
    Object.assign(statusEl.dataset, data || {});
  }

  window.addEventListener('error', (event) => setStatus('error', 'error: ' + event.message));
  window.addEventListener('unhandledrejection', (event) =>
    setStatus('error', 'error: ' + (event.reason && event.reason.message || event.reason)));

  // ---- the REST facade -------------------------------------------------------------------

  function takeTokenFromFragment() {
    const fragment = new URLSearchParams(location.hash.slice(1));
    if (!fragment.has('token')) return;
    sessionStorage.setItem(TOKEN_KEY, fragment.get('token'));
    fragment.delete('token');
    const rest = fragment.toString();
    history.replaceState(null, '', location.pathname + location.search + (rest ? '#' + rest : ''));
  }

  // Paths are relative to the page (/viewer), so the viewer works behind a path prefix too.
  async function apiGet(path) {
    const headers = {Accept: 'application/json'};
    const token = sessionStorage.getItem(TOKEN_KEY);
    if (token) headers.Authorization = 'Bearer ' + token;
    const response = await fetch(path, {headers: headers, cache: 'no-store'});
    const text = await response.text();
    let body = null;
    try {
      body = JSON.parse(text);
    } catch (e) {
      body = null;
    }
    if (!response.ok) {
      let message = body && body.message ? body.status + ': ' + body.message
                                         : 'HTTP ' + response.status;
      if (response.status === 401) message += ' (enter the server\'s bearer token)';
      throw new Error(message);
    }
    if (body === null) throw new Error(path + ': the answer is not JSON');
    return body;
  }

  const pathPart = (value) => encodeURIComponent(value).replace(/%3A/gi, ':');

  async function finishedJob(id) {
    let job = await apiGet('v1/jobs/' + pathPart(id));
    while (!TERMINAL.has(job.state)) {
      const progress = job.progress && job.progress.total
                           ? ' ' + (job.progress.done || 0) + '/' + job.progress.total : '';
      setStatus('loading', 'job ' + id + ' ' + shortName(job.state) + progress + ': waiting');
      job = await apiGet('v1/jobs/' + pathPart(id) + ':wait?timeout=20s');
    }
    return job;
  }

  // Runs task(item, i) for every item, at most SCENE_REQUESTS_IN_FLIGHT at a time, reporting
  // the count done as `what done/total`.
  async function inTurn(items, what, task) {
    let next = 0;
    let done = 0;
    async function takeNext() {
      while (next < items.length) {
        const i = next++;
        await task(items[i], i);
        done++;
        setStatus('loading', what + ' ' + done + '/' + items.length);
      }
    }
    const runners = [];
    for (let k = 0; k < Math.min(SCENE_REQUESTS_IN_FLIGHT, items.length); k++) {
      runners.push(takeNext());
    }
    await Promise.all(runners);
  }

  // ---- what a job shows --------------------------------------------------------------------

  function shortName(name) {
    return String(name || '').replace(/^JOB_(STATE|KIND)_/, '').toLowerCase();
  }

  const matrixOf = (transform) => {
    const m = transform && transform.m;
    if (!m || m.length !== 16) return null;
    return new THREE.Matrix4().set(...m.map(Number));  // row-major, as Matrix4.set takes it
  };

  const fixed = (value, digits) => (value === undefined || value === null)
                                       ? '-' : Number(value).toFixed(digits);

  function durationText(from, to) {
    if (!from || !to) return '-';
    return ((Date.parse(to) - Date.parse(from)) / 1000).toFixed(2) + ' s';
  }

  // The scenes to draw (index into job.sceneRefs, role, placement or 'beside'), the match lines
  // (source id, reference id, consistent) and the metrics rows ([section] or [name, value]).
  function planOf(job) {
    const kind = shortName(job.kind);
    const refs = job.sceneRefs || [];
    const result = job.result || {};
    const rows = [['job'], ['id', job.jobId], ['kind', kind], ['state', shortName(job.state)],
                  ['attempts', job.attempts], ['queued', durationText(job.createTime, job.startTime)],
                  ['ran', durationText(job.startTime, job.endTime)]];
    const plan = {kind: kind, scenes: [], lines: [], rows: rows};
    if (kind === 'mosaic') {
      const mosaic = result.mosaic || {};
      const poses = mosaic.poses || [];
      for (const pose of poses) {
        if (!pose.placed) continue;
        plan.scenes.push({index: pose.sceneIndex || 0, role: 'scene ' + (pose.sceneIndex || 0),
                          matrix: matrixOf(pose.pose) || new THREE.Matrix4()});
      }
      rows.push(['mosaic'], ['scenes', refs.length], ['placed', plan.scenes.length],
                ['unplaced', (mosaic.unplaced || []).join(', ') || 'none']);
      for (const edge of mosaic.edges || []) {
        const r = edge.registration || {};
        rows.push(['edge ' + (edge.srcIndex || 0) + ' \u2192 ' + (edge.refIndex || 0),
                   r.success ? 'inliers ' + (r.inliers || 0) + '/' + (r.correspondences || 0) +
                                   ', fitness ' + fixed(r.fitness, 3) + ', rmse ' +
                                   fixed(r.rmse, 3) + ' m, ' + (r.seed || '')
                             : 'failed: ' + (r.failureReason || 'no estimate')]);
      }
      return plan;
    }
    plan.scenes.push({index: 0, role: 'source', matrix: null},
                     {index: 1, role: 'reference', matrix: new THREE.Matrix4()});
    if (kind === 'register') {
      const r = result.registration || {};
      if (r.success) plan.scenes[0].matrix = matrixOf(r.transform);
      for (const match of r.matchesUsed || []) {
        const best = (match.candidates || [])[0];
        if (best) plan.lines.push([match.srcId || 0, best.refId || 0, !!best.consistent]);
      }
      rows.push(['registration'], ['success', r.success ? 'yes' : 'no: ' + (r.failureReason || '')],
                ['seed', r.seed || '-'], ['inliers', (r.inliers || 0) + ' of ' + (r.correspondences || 0)],
                ['inlier ratio', fixed(r.inlierRatio, 3)], ['fitness', fixed(r.fitness, 3)],
                ['rmse', fixed(r.rmse, 4) + ' m'], ['verified', r.verified ? 'yes' : 'no'],
                ['node matches used', (r.matchesUsed || []).length],
                ['time', fixed(r.elapsedMs, 1) + ' ms']);
      return plan;
    }
    const a = (kind === 'overlap' ? result.overlap : result.align) || {};
    for (const m of a.assignment || []) plan.lines.push([m.srcId || 0, m.refId || 0, !!m.consistent]);
    const v = a.verification || {};
    const consistent = (a.assignment || []).filter((m) => m.consistent).length;
    rows.push([kind === 'overlap' ? 'overlap check' : 'node matching'],
              ['alignment score \u03be', fixed(a.alignmentScore, 3)],
              ['overlapping', (a.overlapping ? 'yes' : 'no') +
                                  (a.overlappingByScore ? ' (by score: yes)' : ' (by score: no)')],
              ['assigned pairs', (a.assignment || []).length + ', ' + consistent + ' consistent'],
              ['unmatched', (a.unmatchedSource || []).length + ' source, ' +
                                (a.unmatchedReference || []).length + ' reference'],
              ['verified', v.verified ? 'yes, coverage ' + fixed(v.coverage, 2)
                                      : (v.attempted ? 'no: ' + (v.failureReason || '') : 'off')]);
    if (kind === 'align') {
      rows.push(['time', 'embed ' + fixed(a.embedMs, 1) + ' ms, match ' + fixed(a.matchMs, 1) + ' ms']);
    } else {
      rows.push(['threshold', fixed(a.threshold, 2)]);
    }
    return plan;
  }

  // ---- drawing -----------------------------------------------------------------------------

  function base64Bytes(text) {
    if (!text) return null;
    const raw = atob(text);
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return bytes;
  }

  // One scene as a group: its points (scene and scan colours), its object boxes, and per object
  // id the centre of its points, all in the scene's own frame.
  function sceneGroup(graph, colour, stride) {
    const objects = graph.objects || [];
    let count = 0;
    for (const o of objects) {
      const n = Math.floor(((o.points && o.points.xyz) || []).length / 3);
      count += Math.ceil(n / stride);
    }
    const positions = new Float32Array(count * 3);
    const sceneColours = new Float32Array(count * 3);
    const scanColours = new Float32Array(count * 3);
    const boxCorners = [];
    const centres = new Map();
    const c = new THREE.Color(colour);
    let hasRgb = false;
    let k = 0;
    for (const o of objects) {
      const xyz = (o.points && o.points.xyz) || [];
      const rgb = base64Bytes(o.points && o.points.rgb);
      const n = Math.floor(xyz.length / 3);
      if (n === 0) continue;
      const lo = [Infinity, Infinity, Infinity];
      const hi = [-Infinity, -Infinity, -Infinity];
      const sum = [0, 0, 0];
      for (let i = 0; i < n; i++) {
        for (let d = 0; d < 3; d++) {
          const value = Number(xyz[3 * i + d]);
          sum[d] += value;
          if (value < lo[d]) lo[d] = value;
          if (value > hi[d]) hi[d] = value;
        }
        if (i % stride !== 0) continue;
        for (let d = 0; d < 3; d++) {
          positions[3 * k + d] = Number(xyz[3 * i + d]);
          sceneColours[3 * k + d] = d === 0 ? c.r : d === 1 ? c.g : c.b;
          scanColours[3 * k + d] = rgb && rgb.length === 3 * n ? rgb[3 * i + d] / 255 : 0.6;
        }
        k++;
      }
      if (rgb && rgb.length === 3 * n) hasRgb = true;
      centres.set(o.id || 0, new THREE.Vector3(sum[0] / n, sum[1] / n, sum[2] / n));
      boxCorners.push([lo, hi]);
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
    geometry.setAttribute('color', new THREE.BufferAttribute(sceneColours, 3));
    const points = new THREE.Points(geometry, new THREE.PointsMaterial(
        {size: 2, sizeAttenuation: false, vertexColors: THREE.VertexColors}));

    const edges = [[0, 1], [1, 3], [3, 2], [2, 0], [4, 5], [5, 7], [7, 6], [6, 4],
                   [0, 4], [1, 5], [2, 6], [3, 7]];
    const boxPositions = new Float32Array(boxCorners.length * edges.length * 6);
    let b = 0;
    for (const [lo, hi] of boxCorners) {
      const corner = (i) => [(i & 1) ? hi[0] : lo[0], (i & 2) ? hi[1] : lo[1],
                             (i & 4) ? hi[2] : lo[2]];
      for (const [from, to] of edges) {
        boxPositions.set(corner(from), b);
        boxPositions.set(corner(to), b + 3);
        b += 6;
      }
    }
    const boxGeometry = new THREE.BufferGeometry();
    boxGeometry.setAttribute('position', new THREE.BufferAttribute(boxPositions, 3));
    const boxColour = c.clone().lerp(new THREE.Color('#ffffff'), 0.45);
    const boxes = new THREE.LineSegments(boxGeometry, new THREE.LineBasicMaterial(
        {color: boxColour, transparent: true, opacity: 0.7}));

    const group = new THREE.Group();
    group.add(points, boxes);
    group.matrixAutoUpdate = false;
    return {group: group, points: points, boxes: boxes, centres: centres, count: count,
            sceneColours: sceneColours, scanColours: hasRgb ? scanColours : null};
  }

  // A placement for a scene drawn beside the reference: its box to the right of the
  // reference's, centred on it in y.
  function besideMatrix(scene, reference) {
    const own = new THREE.Box3().setFromBufferAttribute(
        scene.points.geometry.getAttribute('position'));
    const other = new THREE.Box3().setFromObject(reference.group);
    if (own.isEmpty() || other.isEmpty()) return new THREE.Matrix4();
    const gap = 0.25 * (other.max.x - other.min.x) + 0.5;
    const dy = 0.5 * (other.min.y + other.max.y) - 0.5 * (own.min.y + own.max.y);
    return new THREE.Matrix4().makeTranslation(other.max.x + gap - own.min.x, dy,
                                               other.min.z - own.min.z);
  }

  function matchLines(plan, drawn) {
    const source = drawn.find((d) => d.role === 'source');
    const reference = drawn.find((d) => d.role === 'reference');
    if (!source || !reference || plan.lines.length === 0) return null;
    const positions = [];
    const colours = [];
    const consistent = new THREE.Color(CONSISTENT_LINE);
    const other = new THREE.Color(OTHER_LINE);
    for (const [srcId, refId, isConsistent] of plan.lines) {
      const from = source.centres.get(srcId);
      const to = reference.centres.get(refId);
      if (!from || !to) continue;
      const a = from.clone().applyMatrix4(source.group.matrix);
      const b = to.clone().applyMatrix4(reference.group.matrix);
      positions.push(a.x, a.y, a.z, b.x, b.y, b.z);
      const colour = isConsistent ? consistent : other;
      colours.push(colour.r, colour.g, colour.b, colour.r, colour.g, colour.b);
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
    geometry.setAttribute('color', new THREE.Float32BufferAttribute(colours, 3));
    return new THREE.LineSegments(geometry, new THREE.LineBasicMaterial(
        {vertexColors: THREE.VertexColors}));
  }

  // ---- the page ----------------------------------------------------------------------------

  const view = {renderer: null, scene: null, camera: null, controls: null, drawn: [], lines: null};

  function render() {
    if (view.renderer) view.renderer.render(view.scene, view.camera);
  }

  function ensureRenderer() {
    if (view.renderer) return;
    const canvas = document.createElement('canvas');
    // three.js r111 draws with WebGL 1; the drawing buffer is kept so that a screenshot (or
    // the browser's "save image") shows the map.
    const context = canvas.getContext(
        'webgl', {alpha: false, antialias: false, preserveDrawingBuffer: true});
    if (!context) throw new Error('this browser cannot draw WebGL');
    view.renderer = new THREE.WebGLRenderer({canvas: canvas, context: context});
    view.renderer.setPixelRatio(window.devicePixelRatio || 1);
    view.renderer.setClearColor(new THREE.Color(BACKGROUND));
    $('map').appendChild(canvas);
    view.scene = new THREE.Scene();
    view.camera = new THREE.PerspectiveCamera(50, 1, 0.01, 1000);
    view.camera.up.set(0, 0, 1);  // scenes are z-up
    view.controls = new THREE.OrbitControls(view.camera, canvas);
    view.controls.addEventListener('change', render);
    resize();
    window.addEventListener('resize', () => {
      resize();
      render();
    });
  }

  // The panel covers the right of the window: the map's centre goes to the middle of the rest.
  function resize() {
    const width = Math.max(1, window.innerWidth);
    const height = Math.max(1, window.innerHeight);
    const panel = $('panel').offsetWidth + 8;
    view.renderer.setSize(width, height);
    view.camera.aspect = width / height;
    if (width > 2 * panel) {
      view.camera.setViewOffset(width, height, panel / 2, 0, width, height);
    } else {
      view.camera.clearViewOffset();
    }
    view.camera.updateProjectionMatrix();
  }

  function clearMap() {
    for (const d of view.drawn) {
      view.scene.remove(d.group);
      d.points.geometry.dispose();
      d.points.material.dispose();
      d.boxes.geometry.dispose();
      d.boxes.material.dispose();
    }
    view.drawn = [];
    if (view.lines) {
      view.scene.remove(view.lines);
      view.lines.geometry.dispose();
      view.lines.material.dispose();
      view.lines = null;
    }
  }

  function frameCamera() {
    const box = new THREE.Box3();
    for (const d of view.drawn) box.expandByObject(d.group);
    if (box.isEmpty()) return;
    const centre = box.getCenter(new THREE.Vector3());
    const radius = Math.max(0.5, box.getSize(new THREE.Vector3()).length() / 2);
    view.camera.near = radius / 200;
    view.camera.far = radius * 200;
    view.camera.position.copy(centre).add(
        new THREE.Vector3(0.45, -1.0, 1.25).normalize().multiplyScalar(radius * 2.3));
    view.camera.updateProjectionMatrix();
    view.controls.target.copy(centre);
    view.controls.update();
  }

  function applyOptions() {
    const scan = $('scan-colours').checked;
    for (const d of view.drawn) {
      const colours = scan && d.scanColours ? d.scanColours : d.sceneColours;
      d.points.geometry.setAttribute('color', new THREE.BufferAttribute(colours, 3));
      d.boxes.visible = $('show-boxes').checked;
    }
    if (view.lines) view.lines.visible = $('show-lines').checked;
    render();
  }

  function showMetrics(rows) {
    const table = $('metrics');
    table.textContent = '';
    for (const row of rows) {
      const tr = table.insertRow();
      if (row.length === 1) {
        const th = document.createElement('th');
        th.colSpan = 2;
        th.textContent = row[0];
        tr.appendChild(th);
      } else {
        tr.insertCell().textContent = row[0];
        tr.insertCell().textContent = String(row[1]);
      }
    }
  }

  function showLegend(drawn) {
    const legend = $('legend');
    legend.textContent = '';
    for (const d of drawn) {
      const li = document.createElement('li');
      const swatch = document.createElement('span');
      swatch.className = 'swatch';
      swatch.style.background = d.colour;
      li.appendChild(swatch);
      li.appendChild(document.createTextNode(
          d.role + ': ' + (d.sceneId || d.ref) + ' (' + d.objects + ' objects, ' + d.count +
          ' points)'));
      legend.appendChild(li);
    }
  }

  async function show(jobId) {
    setStatus('loading', 'job ' + jobId + ': loading');
    ensureRenderer();
    clearMap();
    showLegend([]);
    const job = await finishedJob(jobId);
    const plan = planOf(job);
    showMetrics(plan.rows);
    if (job.state !== 'JOB_STATE_SUCCEEDED') {
      const error = job.error || {};
      setStatus('error', 'job ' + jobId + ' ' + shortName(job.state) + ': ' +
                             (error.codeName || '') + ' ' + (error.message || ''));
      render();
      return;
    }
    const refs = job.sceneRefs || [];
    const wanted = plan.scenes.filter((s) => s.index < refs.length);
    // The summaries first (small): how many points there are to draw decides the thinning.
    // Each whole scene then becomes typed arrays as soon as it arrives, so the page never
    // holds more than a few scenes' JSON at once.
    let total = 0;
    await inTurn(wanted, 'scene sizes', async (s) => {
      const summary = await apiGet('v1/scenes/' + pathPart(refs[s.index]));
      total += Number(summary.numPoints || 0);
    });
    const stride = Math.max(1, Math.ceil(total / MAX_POINTS));
    const drawn = new Array(wanted.length);
    await inTurn(wanted, 'scenes', async (s, i) => {
      const answer = await apiGet('v1/scenes/' + pathPart(refs[s.index]) + '?include_scene=true');
      const graph = answer.scene || {objects: []};
      const colour = PALETTE[i % PALETTE.length];
      drawn[i] = Object.assign(sceneGroup(graph, colour, stride), {
        role: s.role, colour: colour, ref: refs[s.index], sceneId: graph.sceneId,
        objects: (graph.objects || []).length, placement: s.matrix});
    });
    view.drawn = drawn;
    // Scenes with a placement first: a scene drawn beside the reference needs its box.
    const reference = view.drawn.find((d) => d.role === 'reference');
    for (const d of view.drawn.filter((d) => d.placement).concat(
             view.drawn.filter((d) => !d.placement))) {
      const matrix = d.placement || (reference ? besideMatrix(d, reference) : new THREE.Matrix4());
      d.group.matrix.copy(matrix);
      view.scene.add(d.group);
      d.group.updateMatrixWorld(true);
    }
    view.lines = matchLines(plan, view.drawn);
    if (view.lines) view.scene.add(view.lines);
    showLegend(view.drawn);
    frameCamera();
    applyOptions();
    const points = view.drawn.reduce((sum, d) => sum + d.count, 0);
    setStatus('ready',
              plan.kind + ' ' + jobId + ': ' + view.drawn.length + ' scenes, ' + points +
                  ' points' + (stride > 1 ? ' (one in ' + stride + ')' : '') +
                  (view.lines ? ', ' + plan.lines.length + ' matches' : ''),
              {points: String(points), scenes: String(view.drawn.length),
               colours: view.drawn.map((d) => d.colour).join(','),
               lines: String(view.lines ? view.lines.geometry.getAttribute('position').count / 2
                                        : 0)});
  }

  function start() {
    takeTokenFromFragment();
    const params = new URLSearchParams(location.search);
    const tokenInput = $('token');
    tokenInput.value = sessionStorage.getItem(TOKEN_KEY) || '';
    $('job').value = params.get('job') || '';
    for (const id of ['scan-colours', 'show-boxes', 'show-lines']) {
      $(id).addEventListener('change', applyOptions);
    }
    $('load').addEventListener('submit', (event) => {
      event.preventDefault();
      if (tokenInput.value) {
        sessionStorage.setItem(TOKEN_KEY, tokenInput.value);
      } else {
        sessionStorage.removeItem(TOKEN_KEY);
      }
      const jobId = $('job').value.trim();
      history.replaceState(null, '', location.pathname + '?job=' + encodeURIComponent(jobId));
      show(jobId).catch((e) => setStatus('error', 'error: ' + e.message));
    });
    if (params.get('job')) {
      show(params.get('job')).catch((e) => setStatus('error', 'error: ' + e.message));
    }
  }

  start();
})();

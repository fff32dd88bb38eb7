// The 3D view: the frame's points (x, y, height above the ground) and the border at ground level,
// drawn with plain WebGL; drag to orbit, wheel to zoom. Editing stays in the top view.
"use strict";

const View3D = (() => {
  const canvas = document.getElementById("view3d");
  let gl = null, program = null, buffers = null, state = null;
  const camera = { yaw: -2.4, pitch: 0.55, distance: 30 };

  const VERTEX = `attribute vec3 position; attribute vec3 color; uniform mat4 mvp; varying vec3 tint;
    void main() { gl_Position = mvp * vec4(position, 1.0); gl_PointSize = 2.0; tint = color; }`;
  const FRAGMENT = `precision mediump float; varying vec3 tint; void main() { gl_FragColor = vec4(tint, 1.0); }`;

  function compile(type, source) {
    const shader = gl.createShader(type);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(shader));
    return shader;
  }
  function init() {
    gl = canvas.getContext("webgl");
    if (!gl) return false;
    program = gl.createProgram();
    gl.attachShader(program, compile(gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(program, compile(gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(program);
    buffers = { points: gl.createBuffer(), pointColors: gl.createBuffer(), border: gl.createBuffer(), borderColors: gl.createBuffer() };
    return true;
  }

  function matrix() { // perspective * look-at, column-major
    const w = canvas.width, h = canvas.height, f = 1 / Math.tan(0.5), near = 0.1, far = 500;
    const eye = [camera.distance * Math.cos(camera.pitch) * Math.cos(camera.yaw),
      camera.distance * Math.cos(camera.pitch) * Math.sin(camera.yaw), camera.distance * Math.sin(camera.pitch)];
    const norm = (v) => { const l = Math.hypot(...v); return v.map((x) => x / l); };
    const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    const zf = norm(eye), xs = norm(cross([0, 0, 1], zf)), ys = cross(zf, xs);
    const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const view = [xs[0], ys[0], zf[0], 0, xs[1], ys[1], zf[1], 0, xs[2], ys[2], zf[2], 0, -dot(xs, eye), -dot(ys, eye), -dot(zf, eye), 1];
    const a = f / (w / h), c = (far + near) / (near - far), d = (2 * far * near) / (near - far);
    const proj = [a, 0, 0, 0, 0, f, 0, 0, 0, 0, c, -1, 0, 0, d, 0];
    const out = new Float32Array(16);
    for (let col = 0; col < 4; col++) for (let row = 0; row < 4; row++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += proj[k * 4 + row] * view[col * 4 + k];
      out[col * 4 + row] = s;
    }
    return out;
  }

  function upload(s) {
    const n = s.count, positions = new Float32Array(3 * n), colors = new Float32Array(3 * n);
    for (let i = 0; i < n; i++) {
      const o = 5 * i, rgb = heightColor(s.cloud[o + 3]), f = s.cloud[o + 4] === 0 ? 1 / 255 : 0.45 / 255;
      positions.set([s.cloud[o], s.cloud[o + 1], s.cloud[o + 3]], 3 * i);
      colors.set([rgb[0] * f, rgb[1] * f, rgb[2] * f], 3 * i);
    }
    const m = s.depths ? s.depths.length : 0, border = new Float32Array(3 * m), borderColors = new Float32Array(3 * m);
    for (let j = 0; j < m; j++) {
      const a = -Math.PI + (j + 0.5) * 2 * Math.PI / m, hex = CATEGORIES[s.cats[j]].color;
      border.set([s.depths[j] * Math.cos(a), s.depths[j] * Math.sin(a), 0.05], 3 * j);
      borderColors.set([1, 3, 5].map((k) => parseInt(hex.slice(k, k + 2), 16) / 255), 3 * j);
    }
    for (const [buffer, data] of [[buffers.points, positions], [buffers.pointColors, colors], [buffers.border, border], [buffers.borderColors, borderColors]]) {
      gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
    }
    state = { points: n, border: m };
  }

  function draw() {
    if (!gl || !state) return;
    canvas.width = canvas.clientWidth; canvas.height = canvas.clientHeight;
    gl.viewport(0, 0, canvas.width, canvas.height);
    gl.clearColor(0.07, 0.07, 0.07, 1); gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.useProgram(program);
    gl.uniformMatrix4fv(gl.getUniformLocation(program, "mvp"), false, matrix());
    const bind = (buffer, name) => {
      const at = gl.getAttribLocation(program, name);
      gl.bindBuffer(gl.ARRAY_BUFFER, buffer); gl.enableVertexAttribArray(at); gl.vertexAttribPointer(at, 3, gl.FLOAT, false, 0, 0);
    };
    bind(buffers.points, "position"); bind(buffers.pointColors, "color");
    gl.drawArrays(gl.POINTS, 0, state.points);
    bind(buffers.border, "position"); bind(buffers.borderColors, "color");
    gl.drawArrays(gl.LINE_LOOP, 0, state.border);
  }

  let drag = null;
  canvas.addEventListener("pointerdown", (e) => { drag = { x: e.clientX, y: e.clientY, yaw: camera.yaw, pitch: camera.pitch }; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    camera.yaw = drag.yaw - (e.clientX - drag.x) * 0.01;
    camera.pitch = Math.min(1.5, Math.max(0.05, drag.pitch + (e.clientY - drag.y) * 0.01));
    draw();
  });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("wheel", (e) => { e.preventDefault(); camera.distance *= Math.exp(e.deltaY * 0.0015); draw(); }, { passive: false });

  return {
    show(s) {
      if (!gl && !init()) { showMessage("This browser has no WebGL: the 3D view is off; the top view works."); return; }
      upload(s); draw();
    },
  };
})();

// The studio's 3D views: stick figures on a floor grid, framed to hold their
// whole motion or following a dancer's root. A view draws one clip, or a
// leader and its partners (one colour each) on the same frame.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

export const COLORS = [0x7fd1ff, 0xffb36b, 0x9be38a, 0xff7bb5, 0xd7c26a, 0xb59cff, 0x6be3d0, 0xff8c6b];

// -------------------------------------------------------------- 3D figures

// A stick figure: bones as lines, joints as small spheres.
class Figure {
  constructor(scene, skeleton, color) {
    this.parents = skeleton.parents;
    const bones = this.parents.filter((p) => p >= 0).length;
    this.lineGeometry = new THREE.BufferGeometry();
    this.lineGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(bones * 6), 3));
    this.lines = new THREE.LineSegments(this.lineGeometry, new THREE.LineBasicMaterial({ color }));
    this.joints = new THREE.InstancedMesh(new THREE.SphereGeometry(0.025, 8, 6),
      new THREE.MeshBasicMaterial({ color }), this.parents.length);
    scene.add(this.lines, this.joints);
    this.matrix = new THREE.Matrix4();
  }
  show(positions, frame) {
    const n = this.parents.length, base = frame * n * 3;
    const line = this.lineGeometry.attributes.position.array;
    let k = 0;
    for (let j = 0; j < n; ++j) {
      const x = positions[base + j * 3], y = positions[base + j * 3 + 1], z = positions[base + j * 3 + 2];
      this.matrix.makeTranslation(x, y, z);
      this.joints.setMatrixAt(j, this.matrix);
      const p = this.parents[j];
      if (p < 0) continue;
      line.set([x, y, z, positions[base + p * 3], positions[base + p * 3 + 1], positions[base + p * 3 + 2]], k);
      k += 6;
    }
    this.lineGeometry.attributes.position.needsUpdate = true;
    this.lineGeometry.computeBoundingSphere();
    this.joints.instanceMatrix.needsUpdate = true;
  }
}

// The sphere around every joint of every frame (at least 0.5 m across).
function clipBounds(clip) {
  const p = clip.positions, min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < p.length; i += 3)
    for (let k = 0; k < 3; ++k) {
      min[k] = Math.min(min[k], p[i + k]);
      max[k] = Math.max(max[k], p[i + k]);
    }
  if (!(min[0] <= max[0])) return null;
  const centre = new THREE.Vector3((min[0] + max[0]) / 2, (min[1] + max[1]) / 2, (min[2] + max[2]) / 2);
  const radius = Math.max(0.25, 0.5 * Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]));
  // body: the farthest any joint gets from its frame's root (what a following camera must hold).
  const n = clip.skeleton.parents.length, root = clip.skeleton.parents.indexOf(-1);
  let body = 0.25;
  for (let f = 0; f < clip.frames; ++f)
    for (let j = 0; j < n; ++j) {
      const a = (f * n + j) * 3, r = (f * n + root) * 3;
      body = Math.max(body, Math.hypot(p[a] - p[r], p[a + 1] - p[r + 1], p[a + 2] - p[r + 2]));
    }
  return { centre, radius, body };
}

// Clips on one skeleton as one clip of all their frames (for bounds that hold every dancer).
function allFrames(clips) {
  if (clips.length === 1) return clips[0];
  const positions = new Float32Array(clips.reduce((n, c) => n + c.positions.length, 0));
  let at = 0;
  for (const c of clips) {
    positions.set(c.positions, at);
    at += c.positions.length;
  }
  return { skeleton: clips[0].skeleton, frames: clips.reduce((n, c) => n + c.frames, 0), positions };
}

// A frame rate as people write it: 120 fps, 29.97 fps (files store 120.0000480000192).
export function fpsText(fps) { return `${Number(Number(fps).toFixed(2))} fps`; }

// A canvas with a floor grid and an orbit camera, playing one clip.
export class View {
  constructor(element) {
    this.element = element;
    this.renderer = new THREE.WebGLRenderer({ antialias: true });
    element.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x0f1114);
    this.scene.add(new THREE.GridHelper(10, 20, 0x444444, 0x2a2a2a));
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.05, 100);
    this.camera.position.set(0, 1.6, 4.5);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 0.9, 0);
    this.figures = [];  // [{figure, clip}]: the first is the one the camera follows
    this.clip = null;
    this.shownFrame = -1;
  }
  // clip: {fps, frames, skeleton, positions}, in `color`; others: [{clip, color}]
  // drawn beside it on the same clock (a duet's partners, as long as its leader).
  load(clip, color = COLORS[0], others = []) {
    for (const f of this.figures) this.scene.remove(f.figure.lines, f.figure.joints);
    this.clip = clip;
    this.figures = [{ clip, color }, ...others]
      .map((c) => ({ clip: c.clip, figure: new Figure(this.scene, c.clip.skeleton, c.color) }));
    this.bounds = clipBounds(allFrames(this.figures.map((f) => f.clip)));
    this.following = false;
    this.fit();
    this.show(0);
  }
  // Shows or hides figure `index` (0: the first clip's).
  setVisible(index, visible) {
    const f = this.figures[index].figure;
    f.lines.visible = f.joints.visible = visible;
  }
  // Frames a sphere of `radius` metres around (x, y, z): the live view, whose dancer moves about.
  frameAround(x, y, z, radius) {
    this.bounds = { centre: new THREE.Vector3(x, y, z), radius, body: radius };
    this.following = false;
    this.fit();
  }
  // Camera back along a slightly raised line until the sphere around every
  // joint of every frame fits the narrower of the two fields of view.
  fit() {
    if (!this.bounds) return;
    const { centre, radius } = this.bounds;
    const vertical = THREE.MathUtils.degToRad(this.camera.fov);
    const horizontal = 2 * Math.atan(Math.tan(vertical / 2) * this.camera.aspect);
    const distance = (radius * 1.08) / Math.sin(Math.min(vertical, horizontal) / 2);
    const direction = new THREE.Vector3(0, 0.3, 1).normalize();
    this.controls.target.copy(centre);
    this.camera.position.copy(centre).addScaledVector(direction, distance);
    this.camera.near = Math.max(0.01, distance - 2 * radius) / 10;
    this.camera.far = distance + 20;
    this.camera.updateProjectionMatrix();
  }
  // Every joint of every frame of the clip, in normalized device coordinates (-1..1), for the browser test.
  projectedExtent() {
    const p = allFrames(this.figures.map((f) => f.clip)).positions, v = new THREE.Vector3();
    let x = 0, y = 0;
    for (let i = 0; i < p.length; i += 3) {
      v.set(p[i], p[i + 1], p[i + 2]).project(this.camera);
      x = Math.max(x, Math.abs(v.x));
      y = Math.max(y, Math.abs(v.y));
    }
    return { x, y };
  }
  show(frame) {
    if (!this.clip || this.clip.frames === 0) return;
    frame = Math.min(frame, this.clip.frames - 1);
    for (const f of this.figures) f.figure.show(f.clip.positions, frame);
    this.shownFrame = frame;
    if (document.getElementById('follow').checked) this.follow(frame);
  }
  // Keep the camera's offset from the root (its floor position, eased over
  // about half a second at 60 fps), seen from the body's size, not the journey's.
  follow(frame) {
    const n = this.clip.skeleton.parents.length, root = this.clip.skeleton.parents.indexOf(-1);
    const p = this.clip.positions, at = (frame * n + root) * 3;
    const goal = new THREE.Vector3(p[at], this.controls.target.y, p[at + 2]);
    if (!this.following) {  // start at the root, at the body's distance
      this.following = true;
      const whole = this.bounds;
      this.bounds = { ...whole, centre: new THREE.Vector3(goal.x, whole.centre.y, goal.z), radius: Math.min(whole.radius, whole.body) };
      this.fit();
      this.bounds = whole;
      return;
    }
    const delta = goal.sub(this.controls.target).multiplyScalar(0.05);
    this.controls.target.add(delta);
    this.camera.position.add(delta);
  }
  render() {
    const w = this.element.clientWidth, h = this.element.clientHeight;
    if (this.renderer.domElement.width !== w || this.renderer.domElement.height !== h) {
      this.renderer.setSize(w, h, false);
      this.camera.aspect = w / Math.max(h, 1);
      this.camera.updateProjectionMatrix();
      this.following = false;
      this.fit();
    }
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
  }
  dispose() {
    this.renderer.dispose();
    this.element.remove();
  }
}

// The 3D view (three.js): the thorax and the right humerus, their frame
// axes, and the elbow's path on a sphere centred on the shoulder; in
// mirror mode also a second arm, the ghost (setGhost).
//
// Coordinates: the scene's world is the ISB thorax frame itself (X
// forward, Y up, Z right). three.js's world is right-handed with Y up,
// and so is the ISB thorax frame, so no axis is remapped: a vector
// [x, y, z] of a sample is a THREE.Vector3(x, y, z). Only the quaternion
// needs care: samples are [w, x, y, z], THREE.Quaternion is (x, y, z, w).
//
// The humerus is modelled in its own ISB frame (Y up the arm from the
// elbow, X forward, Z lateral for the right arm) with the shoulder (the
// glenohumeral centre) at the origin and the elbow at -Y, one unit away:
// the sphere's radius. A forearm bent 90 deg forward (+X) makes the turn
// of the arm about its own long axis visible.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

export const ELBOW_DISTANCE = 1;
const COLORS = { x: 0xf87171, y: 0x4ade80, z: 0x60a5fa, trail: 0xfacc15 };
const MAX_TRAIL = 4000;
const TRAIL_STEP_COS = Math.cos((0.5 * Math.PI) / 180);   // a new point every 0.5 deg
const TRAIL_BREAK_COS = Math.cos((15 * Math.PI) / 180);   // a jump: no line across the sphere
const CAMERA_HOME = new THREE.Vector3(3.2, 1.1, 2.1);
const TARGET_HOME = new THREE.Vector3(0, -0.35, -0.3);

export function threeQuaternion(wxyz) {
  return new THREE.Quaternion(wxyz[1], wxyz[2], wxyz[3], wxyz[0]);
}

// A label as a sprite whose canvas is as wide as its text (with room for
// the dark outline), so that no letter is cut off ("down" once showed as
// "ow"). `scale` sets the size of the letters (their em is 0.75 scale
// in scene units); the sprite is as wide as the text needs. Every label
// made is added to `made`.
const LABEL_FONT_PX = 96;
const LABEL_OUTLINE_PX = 10;
function textSprite(text, color, scale, made) {
  const canvas = document.createElement('canvas');
  const ctx = canvas.getContext('2d');
  const font = `bold ${LABEL_FONT_PX}px system-ui, sans-serif`;
  ctx.font = font;
  const m = ctx.measureText(text);
  // The ink can reach past the advance width (a bold or slanted glyph):
  // the wider of the two, and the outline on both sides, and a margin.
  const ink = Math.max(m.width, (m.actualBoundingBoxLeft ?? 0) + (m.actualBoundingBoxRight ?? m.width));
  const margin = LABEL_OUTLINE_PX + 8;
  canvas.width = Math.ceil(ink) + 2 * margin;
  canvas.height = Math.ceil(LABEL_FONT_PX * 1.25) + 2 * margin;
  ctx.font = font;  // resizing the canvas resets its state
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  ctx.lineWidth = LABEL_OUTLINE_PX;
  ctx.lineJoin = 'round';
  ctx.strokeStyle = '#020617';
  ctx.strokeText(text, canvas.width / 2, canvas.height / 2);
  ctx.fillStyle = `#${color.toString(16).padStart(6, '0')}`;
  ctx.fillText(text, canvas.width / 2, canvas.height / 2);
  const texture = new THREE.CanvasTexture(canvas);
  texture.colorSpace = THREE.SRGBColorSpace;
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: texture, depthTest: false }));
  const height = 0.75 * scale * (canvas.height / LABEL_FONT_PX);
  sprite.scale.set(height * (canvas.width / canvas.height), height, 1);
  sprite.renderOrder = 10;
  made?.push({ text, canvas, sprite });
  return sprite;
}

function arrow(direction, length, radius, color) {
  const group = new THREE.Group();
  const material = new THREE.MeshLambertMaterial({ color });
  const shaftLength = length * 0.8;
  const shaft = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, shaftLength, 16), material);
  shaft.position.y = shaftLength / 2;
  const head = new THREE.Mesh(new THREE.ConeGeometry(radius * 2.6, length - shaftLength, 20), material);
  head.position.y = shaftLength + (length - shaftLength) / 2;
  group.add(shaft, head);
  group.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), direction);
  return group;
}

function axes(length, radius, names, labelScale, labels) {
  const group = new THREE.Group();
  const dirs = [new THREE.Vector3(1, 0, 0), new THREE.Vector3(0, 1, 0), new THREE.Vector3(0, 0, 1)];
  const colors = [COLORS.x, COLORS.y, COLORS.z];
  dirs.forEach((d, i) => {
    group.add(arrow(d, length, radius, colors[i]));
    const label = textSprite(names[i], colors[i], labelScale, labels);
    label.position.copy(d).multiplyScalar(length + labelScale * 0.6);
    group.add(label);
  });
  return group;
}

function circle(normal, color, opacity) {
  const points = [];
  for (let i = 0; i <= 128; i += 1) {
    const a = (i / 128) * Math.PI * 2;
    points.push(new THREE.Vector3(Math.cos(a), 0, Math.sin(a)).multiplyScalar(ELBOW_DISTANCE));
  }
  const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(points),
    new THREE.LineBasicMaterial({ color, transparent: true, opacity }));
  line.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), normal);
  return line;
}

// Lambert shading throughout: cheap enough for software WebGL in a
// classroom laptop or the test's headless browser.
function makeThorax(labels) {
  const group = new THREE.Group();
  const skin = new THREE.MeshLambertMaterial({
    color: 0x94a3b8, transparent: true, opacity: 0.35, depthWrite: false,
  });
  // Proportions of an adult: the shoulder's centre sits about 0.6 humerus
  // lengths lateral to the incisura jugularis (IJ, the ISB thorax origin).
  const midline = -0.62;
  // The trunk: a capsule flattened front to back.
  const trunk = new THREE.Mesh(new THREE.CapsuleGeometry(0.36, 0.55, 8, 24), skin);
  trunk.scale.set(0.55, 1, 1);
  trunk.position.set(-0.05, -0.55, midline);
  // The shoulder girdle, from the IJ out to the shoulder.
  const girdle = new THREE.Mesh(new THREE.CapsuleGeometry(0.07, 0.5, 6, 16), skin);
  girdle.rotation.x = Math.PI / 2;
  girdle.position.set(0, 0.03, midline / 2);
  const neck = new THREE.Mesh(new THREE.CylinderGeometry(0.07, 0.08, 0.22, 16), skin);
  neck.position.set(-0.05, 0.17, midline);
  const head = new THREE.Mesh(new THREE.SphereGeometry(0.17, 24, 16), skin);
  head.position.set(-0.03, 0.42, midline);
  group.add(trunk, girdle, neck, head);
  // The thorax axes at the IJ.
  const frame = axes(0.38, 0.018, ['X', 'Y', 'Z'], 0.15, labels);
  frame.position.set(0.15, 0.05, midline);
  group.add(frame);
  return group;
}

// The humerus and the forearm, in the given materials.
function armShapes(bone, forearmSkin) {
  const group = new THREE.Group();
  const headBall = new THREE.Mesh(new THREE.SphereGeometry(0.11, 24, 16), bone);
  const shaft = new THREE.Mesh(new THREE.CapsuleGeometry(0.055, 0.8, 8, 20), bone);
  shaft.position.y = -0.5;
  // The elbow: the epicondyles' line, along the humerus's Z.
  const elbow = new THREE.Mesh(new THREE.CylinderGeometry(0.05, 0.05, 0.28, 20), bone);
  elbow.rotation.x = Math.PI / 2;
  elbow.position.y = -ELBOW_DISTANCE;
  const forearm = new THREE.Mesh(new THREE.CapsuleGeometry(0.045, 0.42, 8, 16), forearmSkin);
  forearm.rotation.z = -Math.PI / 2;
  forearm.position.set(0.27, -ELBOW_DISTANCE, 0);
  const hand = new THREE.Mesh(new THREE.SphereGeometry(0.065, 20, 12), forearmSkin);
  hand.position.set(0.53, -ELBOW_DISTANCE, 0);
  group.add(headBall, shaft, elbow, forearm, hand);
  return group;
}

function makeHumerus(labels) {
  const group = armShapes(new THREE.MeshLambertMaterial({ color: 0xe2e8f0 }),
    new THREE.MeshLambertMaterial({ color: 0xfb923c }));
  group.add(axes(0.42, 0.012, ['x', 'y', 'z'], 0.12, labels));
  return group;
}

// The student's arm in mirror mode (mirror.js): a cyan wireframe ghost of
// the same arm, without axes, drawn over the solid one.
export const GHOST_COLOR = 0x67e8f9;
function makeGhost() {
  const wire = new THREE.MeshBasicMaterial({
    color: GHOST_COLOR, wireframe: true, transparent: true, opacity: 0.8, depthWrite: false,
  });
  const group = armShapes(wire, wire);
  group.renderOrder = 5;
  group.visible = false;
  return group;
}

// True when WebGL runs on the CPU (SwiftShader, llvmpipe): multisampling
// then costs more frames than it is worth.
export function softwareWebGL() {
  const gl = document.createElement('canvas').getContext('webgl2');
  if (!gl) return false;
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return /swiftshader|llvmpipe|software/i.test(name);
}

export class RigScene {
  constructor(canvas) {
    this.canvas = canvas;
    this.software = softwareWebGL();
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: !this.software });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x020617);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enableDamping = true;
    this.resetView();

    this.scene.add(new THREE.HemisphereLight(0xf8fafc, 0x334155, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(3, 4, 2);
    this.scene.add(sun);

    this.labels = [];  // every text label: {text, canvas, sprite}
    this.scene.add(makeThorax(this.labels));
    this.humerus = makeHumerus(this.labels);
    this.scene.add(this.humerus);
    this.ghost = makeGhost();
    this.scene.add(this.ghost);

    const sphere = new THREE.Mesh(new THREE.SphereGeometry(ELBOW_DISTANCE, 48, 32),
      new THREE.MeshBasicMaterial({ color: 0x93c5fd, transparent: true, opacity: 0.07, depthWrite: false }));
    this.scene.add(sphere);
    this.scene.add(circle(new THREE.Vector3(0, 1, 0), 0x93c5fd, 0.35));  // horizontal, at the shoulder
    this.scene.add(circle(new THREE.Vector3(0, 0, 1), 0x93c5fd, 0.2));   // sagittal
    this.scene.add(circle(new THREE.Vector3(1, 0, 0), 0x93c5fd, 0.2));   // frontal
    // Beside the pole, where the elbow of the hanging arm covers nothing.
    const down = textSprite('down', 0xcbd5e1, 0.16, this.labels);
    down.position.set(0.05, -ELBOW_DISTANCE - 0.05, -0.42);
    this.scene.add(down);

    this.trailPositions = new Float32Array(MAX_TRAIL * 2 * 3);
    this.trailGeometry = new THREE.BufferGeometry();
    this.trailGeometry.setAttribute('position', new THREE.BufferAttribute(this.trailPositions, 3));
    this.trailGeometry.setDrawRange(0, 0);
    this.trailLine = new THREE.LineSegments(this.trailGeometry,
      new THREE.LineBasicMaterial({ color: COLORS.trail }));
    this.trailLine.frustumCulled = false;
    this.scene.add(this.trailLine);
    this.dots = new THREE.InstancedMesh(new THREE.SphereGeometry(0.013, 8, 6),
      new THREE.MeshBasicMaterial({ color: COLORS.trail }), MAX_TRAIL);
    this.dots.count = 0;
    this.dots.frustumCulled = false;
    this.scene.add(this.dots);
    this.elbowMarker = new THREE.Mesh(new THREE.SphereGeometry(0.035, 16, 12),
      new THREE.MeshBasicMaterial({ color: 0xffffff }));
    this.scene.add(this.elbowMarker);
    this.trail = [];  // unit directions of the elbow
    this.segments = 0;
    this.sampleShown = null;
    this.framesRendered = 0;
  }

  resetView() {
    this.camera.position.copy(CAMERA_HOME);
    this.controls.target.copy(TARGET_HOME);
    this.controls.update();
  }

  clearTrail() {
    this.trail = [];
    this.segments = 0;
    this.dots.count = 0;
    this.trailGeometry.setDrawRange(0, 0);
  }

  // Every sample as it arrives: its elbow on the path (so the path is as
  // smooth as the stream however few frames the browser draws).
  addToPath(sample) {
    const q = sample.q_thorax_humerus;
    if (!Array.isArray(q) || q.length !== 4 || !q.every(Number.isFinite)) return;
    const elbow = new THREE.Vector3(0, -1, 0).applyQuaternion(threeQuaternion(q).normalize());
    this.addTrailPoint(elbow.normalize());
  }

  // The sample to draw in the next frame: the arm's pose.
  setSample(sample) {
    const q = sample.q_thorax_humerus;
    if (!Array.isArray(q) || q.length !== 4 || !q.every(Number.isFinite)) return;
    this.humerus.quaternion.copy(threeQuaternion(q)).normalize();
    const elbow = new THREE.Vector3(0, -ELBOW_DISTANCE, 0).applyQuaternion(this.humerus.quaternion);
    this.elbowMarker.position.copy(elbow);
    this.sampleShown = sample;
  }

  // The ghost arm (mirror mode: the student's), at this [w, x, y, z]
  // orientation; hidden for anything else (null, a readout sample).
  setGhost(q) {
    const ok = Array.isArray(q) && q.length === 4 && q.every(Number.isFinite);
    this.ghost.visible = ok;
    if (ok) this.ghost.quaternion.copy(threeQuaternion(q)).normalize();
  }

  // The ghost's orientation [w, x, y, z] as drawn, or null when hidden.
  ghostQuaternion() {
    if (!this.ghost.visible) return null;
    const q = this.ghost.quaternion;
    return [q.w, q.x, q.y, q.z];
  }

  // The solid arm's orientation [w, x, y, z] as drawn.
  armQuaternion() {
    const q = this.humerus.quaternion;
    return [q.w, q.x, q.y, q.z];
  }

  addTrailPoint(dir) {
    const last = this.trail.length ? this.trail[this.trail.length - 1] : null;
    if (last && last.dot(dir) > TRAIL_STEP_COS) return;
    if (this.trail.length >= MAX_TRAIL) {
      const keep = this.trail.slice(MAX_TRAIL / 10);
      this.clearTrail();
      keep.forEach((d) => this.addTrailPoint(d));
    }
    const prev = this.trail.length ? this.trail[this.trail.length - 1] : null;
    this.trail.push(dir);
    const matrix = new THREE.Matrix4().makeTranslation(dir.x * ELBOW_DISTANCE, dir.y * ELBOW_DISTANCE, dir.z * ELBOW_DISTANCE);
    this.dots.setMatrixAt(this.dots.count, matrix);
    this.dots.count += 1;
    this.dots.instanceMatrix.needsUpdate = true;
    if (prev && prev.dot(dir) > TRAIL_BREAK_COS) {
      const base = this.segments * 6;
      this.trailPositions.set([prev.x, prev.y, prev.z, dir.x, dir.y, dir.z].map((v) => v * ELBOW_DISTANCE), base);
      this.segments += 1;
      this.trailGeometry.attributes.position.needsUpdate = true;
      this.trailGeometry.setDrawRange(0, this.segments * 2);
    }
  }

  // The elbow's position in the scene (thorax) frame, for tests and the
  // curious: it must equal -(humerus_axes_thorax.y) of the sample shown.
  elbowPosition() {
    return this.elbowMarker.position.toArray();
  }

  // The path's points (unit directions of the elbow, oldest first), for
  // tests and the curious.
  pathPoints() {
    return this.trail.map((d) => d.toArray());
  }

  render() {
    const w = this.canvas.clientWidth;
    const h = this.canvas.clientHeight;
    const size = this.renderer.getSize(new THREE.Vector2());
    if (w > 0 && h > 0 && (size.x !== w || size.y !== h)) {
      this.renderer.setSize(w, h, false);
      this.camera.aspect = w / h;
      this.camera.updateProjectionMatrix();
    }
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
    this.framesRendered += 1;
  }
}

# clutter-v2: clutter-v1's definition, plus what a benchmark of the method (not of the
# simulator) needs (issue #27, docs/benchmarks.md):
# - labels that execute: every grasp label is executed as a grasp trial executes a method's
#   grasp (semgrasp.sim.grasp_validation; at most 8 per object, nearest its middle first) and
#   kept only when the object is lifted and held; the failures are the images' negatives;
# - views like the viewpoint trials' start (s1: top-down from 0.5-0.6 m, 10-22 cm off the
#   pile, the table's edge and the floor in view) in train, val and test;
# - 4x v1's training scenes; semgrasp's forward shader pack (no start-up lookup table);
# - the images' scenes stored (scenes: every scene's settled objects, sim scenes --kind images)
#   and the trials' (sim grasp / sim viewpoint --scenes clutter-v2:SET): settled once, so every
#   machine renders every image and starts every trial from the same state; each file is
#   checked by its sha256.
# `semgrasp synth --benchmark clutter-v2 OUT` regenerates the images and labels bit for bit on
# one machine (any --workers); scene i is drawn from default_rng([seed, i]).
name: clutter-v2
version: 2
seed: 20261223
validate_grasps: true
preset:
  layout: dense,stacked,dense,discrete   # cycled by scene index
  objects: [6, 12]
  oblique_views: 2
  offset_views: 1
  size: [160, 120]                        # width, height (pixels); the trials' camera too
  camera_height: [0.38, 0.5]
  oblique_elevation: [55.0, 75.0]
  oblique_distance: [0.4, 0.5]
  offset_height: [0.5, 0.6]
  offset_distance: [0.10, 0.22]
  fovy_deg: 50.0
  shader: forward
splits:
  train: {scenes: [0, 1440], views: [t, o1, s1]}
  test_iw: {scenes: [0, 360], views: [o2], kind: image}
  val: {scenes: [1440, 1520], views: [t, o1, o2, s1]}
  test: {scenes: [1520, 1680], views: [t, o1, o2, s1], kind: object}
  test_ow: {scenes: [1520, 1680], views: [o2], kind: object}
scenes: {file: clutter-v2/scenes.json.gz, sha256: 17e92adf6a18d549ea96e33600d57160099bd535ba28e5aedc976883282bb7c8}
trials:
  dense-s0: {file: clutter-v2/dense-s0.json.gz, sha256: 08801378b389c7efee8b4aaab7ee0a4c6dcfcf45bee5d33da65b19df681958ab}
  dense-s1: {file: clutter-v2/dense-s1.json.gz, sha256: b7ac8d17edf5a25a8265cd3ec69b874a77e76373980ba43514f46e51383b73fb}
  stacked-s0: {file: clutter-v2/stacked-s0.json.gz, sha256: 2f6db84c51eba5ddfe6a1dadf7fbdabec4806611f56427b3a13be563fc4f74ae}
  stacked-s1: {file: clutter-v2/stacked-s1.json.gz, sha256: 2fb4b0c5ac94ce7353b500069b9387fb1507f3105babbdde9b3697d44e583e76}
  viewpoint-s0: {file: clutter-v2/viewpoint-s0.json.gz, sha256: e8b989d94768687b46a81630d2396debd0a8d38b52a56a0944480e6c9de7a2dd}
  viewpoint-s1: {file: clutter-v2/viewpoint-s1.json.gz, sha256: 817ae7168e2ce428219951ec7798d2923c5d5c5045d8d2368681ca505b8041c0}

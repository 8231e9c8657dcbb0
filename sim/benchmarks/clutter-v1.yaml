# clutter-v1: the versioned synthetic benchmark the model zoo is trained on and scored on.
# `semgrasp synth --benchmark clutter-v1 OUT` regenerates it bit for bit (any --workers).
# Scene i of the benchmark is drawn from default_rng([seed, i]); a split is a range of scene
# indices (end excluded) and the views of each scene it takes. Scenes of train, val and test
# are disjoint, and every object is sampled afresh in its scene, so val and test share no
# object with train: test is the object-wise (OW) split. test_iw holds the third view (o2)
# of the training scenes: the same objects in an unseen image, the image-wise (IW) split;
# test_ow the same view of the test scenes, so IW and OW compare like with like (oblique views
# are harder than top-down ones).
# `kind` tells records of a split which protocol it is (eval grasp reports IW / OW from it).
name: clutter-v1
version: 1
seed: 20261216
preset:
  layout: dense,stacked,dense,discrete   # cycled by scene index
  objects: [6, 12]
  oblique_views: 2
  size: [160, 120]                        # width, height (pixels); the trials' camera too
  camera_height: [0.38, 0.5]
  oblique_elevation: [55.0, 75.0]
  oblique_distance: [0.4, 0.5]
  fovy_deg: 50.0
  shader: default      # SAPIEN's camera shaders (semgrasp's default is its forward pack)
splits:
  train: {scenes: [0, 360], views: [t, o1]}
  test_iw: {scenes: [0, 360], views: [o2], kind: image}
  val: {scenes: [360, 400], views: [t, o1, o2]}
  test: {scenes: [400, 480], views: [t, o1, o2], kind: object}
  test_ow: {scenes: [400, 480], views: [o2], kind: object}

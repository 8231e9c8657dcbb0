# The sample scoring suite: `semgrasp score --suite sample`. It makes its own data (SAPIEN
# clutter scenes), so it runs on a fresh machine with nothing downloaded, and its checks are
# ones a broken pipeline fails: ground-truth grasps written out as Cornell files and read
# back must all score as correct; an oracle grasp in simulation must lift its target; the
# improved DeepLabV3+ must keep its size and stay lighter than the DeepLabV3+ baseline.
# Timings and the thresholds' reasons: docs/report.md.
name: sample
evaluations:
  - name: data
    run: [synth, "{work}/data", --preset, demo, --scenes, "3", --seed, "0", --overwrite, --quiet]
  - name: check
    run: [check, "{work}/data", --format, voc, --json, "{out}"]
    checks:
      - errors == 0
      - warnings == 0
  - name: cornell
    run: [convert, --from, coco, --to, cornell, "{work}/data/annotations.json", "{work}/cornell",
          --overwrite, --quiet]
  - name: grasp_files
    # the labels themselves as predictions: any loss in conversion, reading or the metric
    # shows up as an accuracy below 1
    run: [eval, grasp-files, "{work}/cornell", "{work}/data", --pred-format, cornell,
          --gt-format, coco, --out, "{out}"]
    checks:
      - grasp_accuracy >= 0.999
  - name: sim_grasp
    # ground-truth grasps executed by the simulated gripper, from clutter-v2's stored scenes
    # (the same start states on every machine): the oracle lifts its target in all 200 of
    # that set (docs/benchmarks.md); a broken plan, gripper or camera model lifts none
    run: [sim, grasp, --method, oracle, --scenes, "clutter-v2:dense-s0", --trials, "4",
          --quiet, --out, "{out}"]
    checks:
      - trials == 4
      - success_rate >= 0.75
  - name: deeplabv3plus_speed
    run: [bench, model, deeplabv3plus, --size, "64", --warmup, "1", --iterations, "2",
          --threads, "1", --out, "{out}"]
  - name: improved_speed
    run: [bench, model, improved_deeplabv3plus, --size, "64", --warmup, "1", --iterations,
          "2", --threads, "1", --out, "{out}"]
    baseline: deeplabv3plus_speed
    checks:
      - params_m >= 5.5
      - params_m <= 6.2
      - params_m < baseline
      - gflops < baseline
      - fps > 0

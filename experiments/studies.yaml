# Every study `python -m dgrasp.reproduce` runs. Each is an ordinary run folder under results/, what
#   dgrasp evaluate experiments/SPEC --out results/OUT --trials TRIALS --grid G... --set S...
# would write. Tiers: `make reproduce` runs tier paper (the paper's figures and the headline settings),
# `make reproduce-all` tiers paper and all (every study), `make reproduce-full` tier full (the headlines, 500 trials).
# A study runs 25 trials a setting at least: enough to read a rate from.

sweeps:  # t_pose sweeps (dgrasp sweep-tpose experiments/tpose.yaml): the paper's Fig. 4–6
  - {out: tpose, tier: paper}
  - {out: tpose-fetch, sets: ["robot=fetch"], tier: paper}

plane_check: {out: tpose-plane, spec: akinola.yaml, samples: 60, tier: all}  # the t_pose plane's lookup vs moves

pictures:  # objects.png (tier all): the objects of the object studies, by name, as --set options
  cuboid: ["object.shape=cuboid", "object.dims=[0.03,0.06,0.05]"]
  cylinder: ["object.shape=cylinder", "object.radius=0.025", "object.height=0.08"]
  duck: ["object.shape=mesh", "object.urdf=duck_vhacd.urdf"]
  random_urdfs: {scale: 0.6, indices: [81, 122, 209, 276, 361, 392, 474, 559, 562, 574, 640, 688, 705, 735, 782, 855, 876, 951, 960, 998]}  # drawn by seed 18

studies:
  # tier paper: the paper's geometry (Fig. 7) with both robots, and the headline settings at 25 trials
  - {out: paper, spec: paper.yaml, grid: ["controller.type=intercept,track"], trials: 25, tier: paper}
  - {out: fetch-paper, spec: paper.yaml, grid: ["controller.type=intercept,track"], sets: ["robot=fetch"], trials: 25, tier: paper}
  - {out: headline/linear-0.5, spec: linear.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.5"], trials: 25, tier: paper}
  - {out: headline/circular-0.3, spec: circular.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.3"], trials: 25, tier: paper}
  - {out: headline/sinusoidal-0.3, spec: sinusoidal.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.3"], trials: 25, tier: paper}
  - {out: headline/static, spec: static.yaml, grid: ["controller.type=intercept,track"], trials: 25, tier: paper}
  - {out: headline/linear-1.0, spec: linear-fast.yaml, grid: ["path.direction,arm.pregrasp=-1,[0.7,0.3];1,[0.7,-0.3]"], sets: ["path.speed=1.0", "controller.type=track"], trials: 25, tier: paper}
  # tier all: every study
  - {out: linear, spec: linear.yaml, grid: ["path.speed=0.05,0.1,0.2,0.3,0.5", "path.direction=-1,1", "controller.type=intercept,track"], trials: 25, tier: all}
  - {out: linear-fast, spec: linear-fast.yaml, grid: ["path.speed=0.7,1.0", "path.direction,arm.pregrasp=-1,[0.7,0.3];1,[0.7,-0.3]", "controller.type=intercept,track"], trials: 25, tier: all}
  - {out: circular, spec: circular.yaml, grid: ["path.speed=0.05,0.1,0.2,0.3,0.5", "controller.type=intercept,track"], trials: 25, tier: all}
  - {out: sinusoidal, spec: sinusoidal.yaml, grid: ["path.speed=0.05,0.1,0.2,0.3,0.5", "controller.type=intercept,track"], trials: 25, tier: all}
  - {out: ablations/lambda, spec: linear.yaml, grid: ["predictor.lam=0.9,0.98,1.0"], sets: ["path.speed=0.3"], trials: 25, tier: all}
  - {out: ablations/k, spec: linear.yaml, grid: ["planner.k=1,4,16"], sets: ["path.speed=0.3"], trials: 25, tier: all}
  - {out: ablations/noise, spec: linear.yaml, grid: ["observer.noise_std=0,0.002,0.005"], sets: ["path.speed=0.3"], trials: 25, tier: all}
  - {out: ablations/omega, spec: circular.yaml, grid: ["predictor.omega=path,auto"], sets: ["path.speed=0.2"], trials: 25, tier: all}
  - {out: compute-cost/paper, spec: paper.yaml, grid: ["planner.ik_call_s=0.0005,0.002,0.01,0.094", "path.speed=0.1,0.3"], sets: ["planner.ik_timeout=2"], trials: 25, tier: all}
  - {out: compute-cost/dgrasp, spec: linear.yaml, grid: ["planner.ik_call_s=0.0005,0.002,0.01,0.094", "path.speed=0.1,0.3"], sets: ["planner.ik_timeout=2"], trials: 25, tier: all}
  - {out: camera-linear, spec: linear.yaml, grid: ["path.speed=0.1,0.3"], sets: ["observer.type=camera", "observer.noise_std=0", "observer.rate_hz=30"], trials: 25, tier: all}
  - {out: camera-circular, spec: circular.yaml, sets: ["observer.type=camera", "observer.noise_std=0", "observer.rate_hz=30"], trials: 25, tier: all}
  - {out: camera-sinusoidal, spec: sinusoidal.yaml, sets: ["observer.type=camera", "observer.noise_std=0", "observer.rate_hz=30"], trials: 25, tier: all}
  - {out: forgetting/constant/lam, spec: linear.yaml, grid: ["predictor.lam=1.0,0.995,0.98,0.95", "predictor.detector=off,cusum"], sets: ["controller.type=intercept"], trials: 25, tier: all}
  - {out: forgetting/constant/memory, spec: linear.yaml, grid: ["predictor.memory_s=0.5,1,2", "predictor.detector=off,cusum"], sets: ["controller.type=intercept"], trials: 25, tier: all}
  - {out: forgetting/constant/track, spec: linear.yaml, grid: ["predictor.detector=off,cusum"], sets: ["controller.type=track"], trials: 25, tier: all}
  - {out: forgetting/step-up/lam, spec: profiles.yaml, grid: ["predictor.lam=1.0,0.995,0.98,0.95", "predictor.detector=off,cusum"], sets: ["controller.type=intercept"], trials: 25, tier: all}
  - {out: forgetting/step-up/memory, spec: profiles.yaml, grid: ["predictor.memory_s=0.5,1,2", "predictor.detector=off,cusum"], sets: ["controller.type=intercept"], trials: 25, tier: all}
  - {out: forgetting/step-up/track, spec: profiles.yaml, grid: ["predictor.detector=off,cusum"], sets: ["controller.type=track"], trials: 25, tier: all}
  - {out: forgetting/step-down/lam, spec: profiles.yaml, grid: ["predictor.lam=1.0,0.995,0.98,0.95", "predictor.detector=off,cusum"], sets: ["path.speed=0.3", "path.profile.to=0.1", "controller.type=intercept"], trials: 25, tier: all}
  - {out: forgetting/step-down/memory, spec: profiles.yaml, grid: ["predictor.memory_s=0.5,1,2", "predictor.detector=off,cusum"], sets: ["path.speed=0.3", "path.profile.to=0.1", "controller.type=intercept"], trials: 25, tier: all}
  - {out: forgetting/step-down/track, spec: profiles.yaml, grid: ["predictor.detector=off,cusum"], sets: ["path.speed=0.3", "path.profile.to=0.1", "controller.type=track"], trials: 25, tier: all}
  - {out: forgetting/segments/lam, spec: segments.yaml, grid: ["predictor.lam=1.0,0.995,0.98,0.95", "predictor.detector=off,cusum"], sets: ["controller.type=intercept"], trials: 25, tier: all}
  - {out: forgetting/segments/memory, spec: segments.yaml, grid: ["predictor.memory_s=0.5,1,2", "predictor.detector=off,cusum"], sets: ["controller.type=intercept"], trials: 25, tier: all}
  - {out: forgetting/segments/track, spec: segments.yaml, grid: ["predictor.detector=off,cusum"], sets: ["controller.type=track"], trials: 25, tier: all}
  - {out: forgetting/random/lam, spec: random_speed.yaml, grid: ["predictor.lam=1.0,0.995,0.98,0.95", "predictor.detector=off,cusum"], sets: ["controller.type=intercept"], trials: 25, tier: all}
  - {out: forgetting/random/memory, spec: random_speed.yaml, grid: ["predictor.memory_s=0.5,1,2", "predictor.detector=off,cusum"], sets: ["controller.type=intercept"], trials: 25, tier: all}
  - {out: forgetting/random/track, spec: random_speed.yaml, grid: ["predictor.detector=off,cusum"], sets: ["controller.type=track"], trials: 25, tier: all}
  - {out: akinola/task, spec: akinola.yaml, grid: ["path.speed=0.03,0.05", "path.profile.type=constant,segments", "controller.type=intercept,track"], trials: 25, tier: all}
  - {out: akinola/beyond, spec: akinola.yaml, grid: ["path.speed=0.1,0.5", "path.profile.type=constant,segments", "controller.type=intercept,track"], trials: 25, tier: all}
  - {out: objects/cuboid-linear, spec: linear.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.2", "object.shape=cuboid", "object.dims=[0.03,0.06,0.05]"], trials: 25, tier: all}
  - {out: objects/cylinder-linear, spec: linear.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.2", "object.shape=cylinder", "object.radius=0.025", "object.height=0.08"], trials: 25, tier: all}
  - {out: objects/duck-linear, spec: linear.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.2", "object.shape=mesh", "object.urdf=duck_vhacd.urdf"], trials: 25, tier: all}
  - {out: objects/cuboid-circular, spec: circular.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.2", "object.shape=cuboid", "object.dims=[0.03,0.06,0.05]"], trials: 25, tier: all}
  - {out: objects/random-linear, spec: linear.yaml, grid: ["object.index=81,122,209,276,361,392,474,559,562,574,640,688,705,735,782,855,876,951,960,998", "controller.type=intercept,track"], sets: ["path.speed=0.2", "object.shape=random_urdf", "object.scale=0.6"], trials: 25, tier: all}
  # held-out: 50 random_urdfs no test or study tunes on, drawn by seed 34 from the 1000 less the tuned ones above,
  # every object.index of tests/ and experiments/, the ones looked at while the grasp's hold criterion and the
  # waiting hand's close were built and checked (seed 33's first draw among them), and 168 (its vertices are NaN):
  # tests/test_studies.py draws them again
  - {out: objects/random-held-out, spec: linear.yaml, grid: ["object.index=12,68,114,134,143,147,164,181,183,219,235,270,273,277,279,307,330,354,359,379,389,394,401,412,436,470,515,544,563,591,630,650,656,700,737,757,786,800,803,832,842,859,869,879,888,897,912,916,962,985", "controller.type=intercept,track"], sets: ["path.speed=0.2", "object.shape=random_urdf", "object.scale=0.6"], trials: 25, tier: all}
  - {out: mobile/static, spec: static.yaml, grid: ["controller.type=intercept,track"], trials: 80, tier: all}
  - {out: mobile/approach-0.1, spec: mobile.yaml, grid: ["robot=panda,fetch", "base.wait=false,true", "controller.type=intercept,track"], trials: 25, tier: all}
  - {out: mobile/approach-0.05, spec: mobile.yaml, grid: ["base.wait=false,true", "controller.type=intercept,track"], sets: ["base.velocity=[0.05,0]", "base.start=[-0.175,0]", "base.stop_at=3.5"], trials: 25, tier: all}
  - {out: mobile/belt-same, spec: paper.yaml, grid: ["robot=panda,fetch", "controller.type=intercept,track"], sets: ["base.velocity=[0,-0.1]", "base.start=[0,0.2]", "base.stop_at=5"], trials: 25, tier: all}
  - {out: mobile/belt-opposite, spec: paper.yaml, grid: ["robot=panda,fetch", "controller.type=intercept,track"], sets: ["base.velocity=[0,0.1]", "base.start=[0,-0.2]", "base.stop_at=5"], trials: 25, tier: all}
  # tier full: the headline settings, powered (500/500 has a Wilson 95 % lower bound of 0.992)
  - {out: full/paper, spec: paper.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.1"], trials: 500, tier: full}
  - {out: full/fetch-paper, spec: paper.yaml, grid: ["controller.type=intercept,track"], sets: ["robot=fetch", "path.speed=0.1"], trials: 500, tier: full}
  - {out: full/linear-0.5, spec: linear.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.5"], trials: 500, tier: full}
  - {out: full/circular-0.3, spec: circular.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.3"], trials: 500, tier: full}
  - {out: full/sinusoidal-0.3, spec: sinusoidal.yaml, grid: ["controller.type=intercept,track"], sets: ["path.speed=0.3"], trials: 500, tier: full}
  - {out: full/static, spec: static.yaml, grid: ["controller.type=intercept,track"], trials: 500, tier: full}

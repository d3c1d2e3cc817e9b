"""dgrasp.tpose: the planner's move-time tables t_pose, as one subsystem.

`sweep` measures t_pose(y) along the pre-grasp line (the paper's sweep, `dgrasp sweep-tpose`), `plane` measures
t_pose(x, y, yaw) over the table plane for belts at any pose, `lookup` reads either by interpolation, and `cache`
keys, keeps, checks and builds them: `cache.table_for(spec)` is the table a trial's planner reads.

May import: sim (to measure), planning, motion, spec, and dgrasp's shared modules.
"""

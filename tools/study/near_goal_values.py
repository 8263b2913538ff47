#!/usr/bin/env python3
"""Q-values of a learned primary policy along the scripted (toward-goal) path of the free test
configurations, by distance to the goal (docs/learning.md, "Failure analysis"): Q of the
toward move, the best other move and the no-op, and how often the greedy action is the
toward move. One step from the goal the toward move earns the reward of 10 outright.

  PYTHONPATH=build/host/python /usr/bin/python3 tools/study/near_goal_values.py MODEL [REWARD_SCALE]
"""
import sys, math, numpy as np
sys.path.insert(0,'build/host/python')
import slowfeat
test = slowfeat.sample_config_sets("primary", 2026, 0, 100, 100)["test"]
net = slowfeat.QNetwork.load(sys.argv[1])
scale = float(sys.argv[2]) if len(sys.argv) > 2 else 1.0
rows=[]
env = slowfeat.TwinEnv("primary", configs=test, seed=1)
for i in range(len(test)):
    obs, info = env.reset(seed=1) if i == 0 else env.reset()
    if info['path_blocked']:
        continue
    while True:
        d=np.array(info['goal'])-np.array(info['tip']); tow=int(round(math.atan2(d[1],d[0])/(math.pi/4)))%8
        q,_=net.forward(obs); q=np.asarray(q).ravel()/scale
        g=int(q.argmax()); near=int(g<8 and min((g-tow)%8,(tow-g)%8)<=1)
        rows.append((info['d_tip_goal'], q[tow], np.delete(q[:8],tow).max(), q[8], int(g==tow), near))
        obs, r, term, trunc, info = env.step(tow)
        if term or trunc: break
rows=np.array(rows)
for lo,hi in [(0.05,0.07),(0.07,0.1),(0.1,0.15),(0.15,0.25),(0.25,0.4),(0.4,1.2)]:
    m=(rows[:,0]>=lo)&(rows[:,0]<hi)
    print(f"d {lo:.2f}-{hi:.2f}: n {m.sum():4d}  Q(toward) {np.median(rows[m,1]):.2f}  max Q(other moves) {np.median(rows[m,2]):.2f}  Q(noop) {np.median(rows[m,3]):.2f}  greedy=toward {100*rows[m,4].mean():.0f} %, within 45 degrees of it {100*rows[m,5].mean():.0f} %")

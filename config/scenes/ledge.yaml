# The paper's elevated floor (Sec. VI, Fig. 7): the robot starts on a platform whose
# edge is 0.30 m ahead in +X and crawls off it. The paper gives no height; 0.30 m is
# more than a limb (L = 0.24 m): on lower platforms the front limb reaches the floor
# and the twin straddles the edge (measured at 0.15 and 0.20 m), at 0.25 m and up it
# topples onto another limb. See the README, "Digital twin".
start: [0.0, 0.0]            # the robot stands on the platform's top (raised automatically)
boxes:
  - name: ledge
    size: [1.0, 1.0, 0.30]   # 1 m x 1 m, 0.30 m high
    pos: [-0.20, 0.0, 0.15]  # edge at x = +0.30 m, 0.08 m ahead of limb 2's tip

# A textured box ahead of the robot (issue 11, depth in the loop): its front face is
# 1.1 m ahead of the start point, 1.5 m wide and 0.8 m tall, so the stereo camera on
# limb 1's tip (0.3 m up) sees it fill the central range region while crawling forward.
# tetrabot twin --mode forward --rho 0.12 --seconds 8 --scene config/scenes/box_ahead.yaml
boxes:
  - name: box
    size: [0.1, 1.5, 0.8]
    pos: [1.15, 0.0, 0.4]

name: corridor_visitors
title: Visitors in the main corridor
source: the paper's hospital setting; groups and reactions after HuNavSim (Pérez-Higueras et al. 2023)
description: >-
  The robot drives the main corridor of the built-in hospital among visitors: half of the
  ten people walk in groups of two or three, two stand talking somewhere on the map, and some
  react to the robot (stop surprised, come to look at it, or keep away from it); a nurse
  walks the corridor toward the robot.
approximation: >-
  The crowd's behaviours are the engine's (docs/crowd.md): walking groups with Moussaïd's
  forces, a standing conversation (an F-formation) at a random free point, HuNavSim's
  reactions in the given shares; where the conversation stands and who reacts how is drawn
  at each episode.
map: hospital
robot:
  start: [11.5, 12.5]
  heading: 0
  goal: [31.0, 12.5]
  jitter: {start: [0.3, 0.3], heading: 10, goal: [0.5, 0.3]}
people:
  - start: [30.0, 11.8]
    waypoints: [[11.0, 11.8]]
    speed: 1.4
    delay: 2.0
    jitter: {start: [1.0, 0.15], speed: 0.15, delay: 2.0}
crowd: 10
world:
  crowd.groups.fraction: 0.5
  crowd.groups.size_max: 3
  crowd.conversations.count: 1
  crowd.conversations.size_max: 2
  crowd.reaction.surprised: 0.2
  crowd.reaction.curious: 0.1
  crowd.reaction.scared: 0.1
time_limit: 45

name: reception_queue_and_corridor_talk
title: A queue at reception and a conversation in the corridor
source: the paper's hospital setting; F-formations after Kendon (1990)
description: >-
  Four people queue at the reception desk of the lobby, and three visitors stand talking
  on the north side of the main corridor, taking up half of its 2.8 m. The robot leaves the
  lobby past the queue's tail and drives the corridor east, going around the conversation
  without cutting through it; a nurse walks toward it and four more people walk between
  rooms.
approximation: >-
  The queue and the conversation are the engine's (docs/crowd.md, "Gatherings at given
  spots"): the queue is served at its head (a 20 s mean service time) and kept at four by
  walkers joining its tail; the conversation's members stand on a circle facing its centre,
  at a turn drawn at each episode, for the whole episode. The robot is not told where the
  o-space is: it sees the members with its lidar.
map: hospital
robot:
  start: [6.5, 11.5]
  heading: 0
  goal: [31.0, 12.5]
  jitter: {start: [0.3, 0.3], heading: 10, goal: [0.5, 0.3]}
people:
  - start: [30.0, 11.8]
    waypoints: [[11.0, 11.8]]
    speed: 1.3
    delay: 3.0
    jitter: {start: [1.0, 0.15], speed: 0.15, delay: 2.0}
crowd: 4
gatherings:
  queues:
    - {head: reception, direction: [1, 0], length: 4}
  conversations:
    - {centre: [15.5, 13.1], size: 3, radius: 0.55}
time_limit: 50

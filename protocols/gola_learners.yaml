# yaml-language-server: $schema=schema/hrcstudy-protocol.schema.json
# Two learners as two conditions of one study: GOLA-HRC (Table 1) and Gaussian-process
# Bayesian optimisation with the same budget of task cycles, beside the paper's Fixed pose.
# docs/learners.md compares the learners on the same virtual workers and says what the
# comparison means for a real study; as it advises, the camera films the workers from the side.
schema_version: 1
study:
  id: gola_learners
  title: "Learnt (GOLA) against Learnt (Bayesian): two board-pose learners (simulated)"
  description: >
    Twenty virtual workers insert wires into a breadboard held by a simulated Sawyer arm at
    three board poses in random order, three repetitions each: the pose GOLA-HRC learns,
    the pose Bayesian optimisation learns in 18 task cycles, and the Fixed pose.
  reference: "GOLA-HRC, Improving Workers' Musculoskeletal Health During Human-Robot Collaboration Through Reinforcement Learning"
seed: 20001
design:
  counterbalancing: random
  repetitions: 3
conditions:
  - name: Learnt GOLA
    label: Learnt (GOLA)
    description: the pose GOLA-HRC converges to (Table 1; eq. 9 stops it)
    settings: {placement: learnt, learner: {kind: gola}}
  - name: Learnt Bayesian
    label: Learnt (Bayesian)
    description: the pose Gaussian-process Bayesian optimisation leaves after 18 task cycles
    settings: {placement: learnt, learner: {kind: bayesian, max_cycles: 18}}
  - name: Fixed
    description: 50th-percentile elbow height of the population, 0 deg
    settings: {placement: fixed, height_m: 1.055, pitch_deg: 0.0}
instruments:
  after_each_condition: [hrc_questionnaire]
participants:
  kind: simulated
  count: 20
  sex: {female: 10, male: 10}
  height_m: {mean: 1.72, sd: 0.11, min: 1.45, max: 2.00}
  mass_kg: {mean: 73, sd: 15, min: 45, max: 130}
apparatus:
  kind: gola_sim
  learner: {kind: gola}   # Table 1; the conditions name their own learners
  pictures: none
  cap:
    weights: {neck: 1, trunk: 1, upper_arm: 1, lower_arm: 1, knee: 1}
    power: 1
  camera_placement:                 # at the worker's right, the working arm's side: from the front the learners
    distance_m: 2.9                 # lose most of the CAP's differences (docs/learners.md, "Where the camera stands")
    azimuth_deg: -90.0
    elevation_deg: 5.9              # about chest height, 1.3 m
    target_m: [0.1, 0.0, 1.0]
analyses:
  - kind: within_conditions
    title: CAP by board pose
    measures: [cap]
  - kind: within_conditions
    title: Ground-truth CAP by board pose (simulation only)
    measures: [cap_true]
  - kind: participant_measures
    title: Task cycles spent learning
    measures: [gola_cycles]
  - kind: learning_curves
    title: CAP against learning step
    log: gola_iterations
    y: [cap]

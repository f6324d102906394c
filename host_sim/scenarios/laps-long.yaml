# laps for 25 laps (300 s): does what the learning gains keep, and does anything drift?
base: laps
name: laps-long
task:
  duration_s: 300.0

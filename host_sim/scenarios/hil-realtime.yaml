# paper-robust at a 10 ms control period, for host-in-the-loop runs in real time inside the QEMU
# guest, which cannot keep a 1 ms cycle (the emulated machine is about 25 times slower than the
# host). K_v scales with the rate, keeping K_v·dt as in paper-robust (see its comment).
base: paper-robust
name: hil-realtime
task:
  control_period_s: 0.01
controller:
  adaptive:
    kv: [10.0, 10.0]
    # The emulated machine stalls for tens of milliseconds now and then; a 50 ms limit on the
    # feature's age stopped every run there within seconds. (On a real board keep paper's 50 ms.)
    feature_max_age_s: 0.5

#!/usr/bin/env bash
# The README's scaling table: env-steps/s as J, K, N and M grow
# (skycell bench, one thread). Build first: cargo build --release
set -euo pipefail
B=${SKYCELL:-./target/release/skycell}
run() {
  printf '| %s | ' "$1"
  "$B" bench --steps "${STEPS:-1000000}" "${@:2}" |
    python3 -c "import json,sys; d=json.load(sys.stdin); print('%.0f | %.0f | %.0f |' % (d['env_steps_per_s'], d['abs_steps_per_s'], d['alloc_calls_per_s']))"
}
run "paper (J=2, K=20, N=8, M=30)"
run "J=1" --set 'abs.start=[[50,50]]' --set 'abs.end=[[2950,2950]]'
run "J=4" --set 'abs.start=[[50,50],[2950,50],[50,2950],[2950,2950]]' --set 'abs.end=[[2950,2950],[50,2950],[2950,50],[50,50]]'
run "J=8" --set 'abs.start=[[50,50],[2950,50],[50,2950],[2950,2950],[1550,50],[50,1550],[2950,1550],[1550,2950]]' --set 'abs.end=[[2950,2950],[50,2950],[2950,50],[50,50],[1550,2950],[2950,1550],[50,1550],[1550,50]]'
run "K=100 (uniform)" --set users.layout=uniform --set users.count=100
STEPS=200000 run "K=1000 (uniform)" --set users.layout=uniform --set users.count=1000
run "N=32" --set channel.subchannels=32
STEPS=300000 run "N=128" --set channel.subchannels=128
run "M=100 (T=300)" --set area.grid=100 --set flight.steps=300
run "M=300 (T=800)" --set area.grid=300 --set flight.steps=800

#!/usr/bin/env bash
# Copyright 2026 The Lunar Lander Service Authors.
#
# Soak run (not a CI test): one lander-server on loopback under `lander-client load` with
# churn (stream lives cut short mid-request, then reconnected) for a set time, the server's
# RSS, open fds, live envs and sessions sampled every few seconds. Fails if
#   - any request or stream failed other than by the churn's own cancellations,
#   - envs or sessions are still live on the server after the run,
#   - RSS or open fds keep growing after warm-up (median RSS of the last quarter of the
#     samples more than max(5 %, 16 MiB) above that of the first quarter after warm-up;
#     fds more than 4 above),
#   - the server does not exit 0 on SIGTERM.
# Writes the samples (CSV) and a plot of RSS over time (gnuplot PNG).
#   scripts/soak.sh [--build-dir build] [--minutes 10] [--sessions 200] [--envs 4]
#                   [--churn 0.5] [--churn-mean-seconds 3] [--sample-every 5]
#                   [--warmup-minutes 2] [--out DIR] [--plot docs/images/soak_rss.png]
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build minutes=10 sessions=200 envs=4 churn=0.5 churn_mean=3 sample_every=5
warmup_minutes=2 out='' plot=docs/images/soak_rss.png
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) build_dir=$2; shift 2 ;;
    --minutes) minutes=$2; shift 2 ;;
    --sessions) sessions=$2; shift 2 ;;
    --envs) envs=$2; shift 2 ;;
    --churn) churn=$2; shift 2 ;;
    --churn-mean-seconds) churn_mean=$2; shift 2 ;;
    --sample-every) sample_every=$2; shift 2 ;;
    --warmup-minutes) warmup_minutes=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --plot) plot=$2; shift 2 ;;
    -h|--help) sed -n '3,17p' "$0"; exit 0 ;;
    *) echo "soak.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
awk -v m="$minutes" 'BEGIN { exit !(m > 0 && m <= 24 * 60) }' ||
  { echo "soak.sh: --minutes must be in (0, 1440]" >&2; exit 2; }
server_bin=$build_dir/server/lander-server
client_bin=$build_dir/client/lander-client
for bin in "$server_bin" "$client_bin"; do
  [[ -x $bin ]] || { echo "soak.sh: $bin not built (cmake --build $build_dir)" >&2; exit 1; }
done
out=${out:-$(mktemp -d)}
mkdir -p "$out"
csv=$out/soak_samples.csv

"$server_bin" --listen 127.0.0.1:0 --metrics 127.0.0.1:0 --workers 2 --log-level warn \
  --max-envs 20000 --max-envs-per-client 0 >"$out/ready" 2>"$out/server.log" &
server_pid=$!
trap '[[ -n $server_pid ]] && kill -KILL $server_pid 2>/dev/null; true' EXIT
grpc_address=
for _ in $(seq 100); do
  grpc_address=$(sed -n 's/^lander-server listening grpc=\([^ ]*\) .*/\1/p' "$out/ready")
  [[ -n $grpc_address ]] && break
  kill -0 "$server_pid" 2>/dev/null || { echo "soak.sh: lander-server exited" >&2; exit 1; }
  sleep 0.1
done
[[ -n $grpc_address ]] || { echo "soak.sh: lander-server printed no ready line" >&2; exit 1; }
metrics_address=$(sed -n 's/^lander-server listening grpc=[^ ]* metrics=\([^ ]*\)$/\1/p' "$out/ready")

failures=()
seconds=$(awk -v m="$minutes" 'BEGIN { print m * 60 }')
echo "soak.sh: $minutes min, $sessions sessions x $envs envs, churn $churn (mean life" \
  "${churn_mean} s), samples every $sample_every s into $csv"
if ! "$client_bin" --server "$grpc_address" load --sessions "$sessions" --envs "$envs" \
    --seconds "$seconds" --churn "$churn" --churn-mean-seconds "$churn_mean" \
    --metrics "$metrics_address" --sample-every "$sample_every" --samples-csv "$csv" \
    | tee "$out/load.txt"; then
  failures+=("the load run failed (errors other than churn's, or envs left live; see above)")
fi

kill -TERM "$server_pid"
server_rc=0
wait "$server_pid" || server_rc=$?
server_pid=
((server_rc == 0)) || failures+=("lander-server exited $server_rc on SIGTERM")

# Growth after warm-up, from the samples.
read -r verdict summary < <(awk -F, -v warm="$(awk -v w="$warmup_minutes" 'BEGIN { print w * 60 }')" '
  NR > 1 && $1 >= warm { t[n] = $1; rss[n] = $2; fds[n] = $3; n++ }
  function median(a, from, to,   i, j, k, tmp, m) {
    m = 0
    for (i = from; i < to; i++) tmp[m++] = a[i]
    for (i = 1; i < m; i++) { k = tmp[i]; for (j = i - 1; j >= 0 && tmp[j] > k; j--) tmp[j + 1] = tmp[j]; tmp[j + 1] = k }
    return tmp[int(m / 2)]
  }
  function maxof(a, from, to,   i, m) { m = a[from]; for (i = from; i < to; i++) if (a[i] > m) m = a[i]; return m }
  END {
    if (n < 8) { print "short", "too few samples after warm-up (" n ")"; exit }
    q = int(n / 4)
    r0 = median(rss, 0, q); r1 = median(rss, n - q, n)
    f0 = maxof(fds, 0, q); f1 = maxof(fds, n - q, n)
    allow = r0 * 0.05; if (allow < 16 * 1048576) allow = 16 * 1048576
    bad = (r1 - r0 > allow) || (f1 - f0 > 4)
    printf "%s rss_after_warmup_MiB=%.1f rss_end_MiB=%.1f growth_MiB=%.1f fds_after_warmup=%d fds_end=%d samples=%d\n",
      bad ? "growing" : "flat", r0 / 1048576, r1 / 1048576, (r1 - r0) / 1048576, f0, f1, n
  }' "$csv")
echo "soak.sh: after warm-up: $summary"
[[ $verdict == flat ]] || failures+=("RSS or fds after warm-up: $verdict ($summary)")

if command -v gnuplot >/dev/null; then
  mkdir -p "$(dirname "$plot")"
  gnuplot <<EOF
set terminal pngcairo size 800,400 font ",10"
set output "$plot"
set datafile separator ","
set key bottom right box opaque
set xlabel "seconds"
set ylabel "server RSS (MiB)"
set y2label "live envs / open fds"
set y2tics
set ytics nomirror
set yrange [0:*]
set y2range [0:*]
set title "lander-server under load with churn: $sessions sessions x $envs envs, churn $churn, $minutes min"
plot "$csv" every ::1 using 1:(\$2/1048576) with lines lw 2 lc rgb "#1f4e9c" title "RSS (MiB)", \
     "$csv" every ::1 using 1:4 axes x1y2 with lines lc rgb "#2ca02c" title "live envs", \
     "$csv" every ::1 using 1:3 axes x1y2 with lines lc rgb "#d62728" title "open fds"
EOF
  echo "soak.sh: plot in $plot"
fi

if ((${#failures[@]} > 0)); then
  printf 'soak.sh: FAILED: %s\n' "${failures[@]}" >&2
  exit 1
fi
echo "soak.sh: passed (samples in $csv)"

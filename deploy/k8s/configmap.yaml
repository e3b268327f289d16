# The run configuration and the two process wrappers, mounted at /etc/navrl in every navrl
# pod. config.yaml takes the same keys as any navrl --config file (navrl config --config FILE
# validates it and prints the effective configuration). Editing it takes effect for pods
# started afterwards: kubectl rollout restart statefulset/navrl-learner deployment/navrl-actor.
apiVersion: v1
kind: ConfigMap
metadata:
  name: navrl-config
  namespace: navrl
  labels:
    app.kubernetes.io/part-of: navrl
data:
  config.yaml: |
    # Applied over the embedded defaults and the preset. run.run_dir is not set here: the
    # learner StatefulSet puts it on its volume (NAVRL_RUN_DIR in learner.yaml), and
    # dds.discovery comes from NAVRL_DISCOVERY in each pod.
    run:
      preset: fast              # fast (128x72 depth) or thesis (480x270)
      run_id: k8s               # DDS topic prefix: every pod of the run must agree
      seed: 1
    dds:
      profile: multihost        # UDPv4 + the discovery server; no shared memory across pods
    ppo:
      mode: async               # actors never wait for an update: scaling is free at any time
    learner:
      checkpoint_every: 25      # a rescheduled learner resumes from here
    train:
      max_minutes: 60           # budget per learner process (a resumed one gets it again)

  learner.sh: |
    #!/bin/sh
    # The learner under a StatefulSet, which restarts its container whatever the exit code:
    # - a run with a checkpoint continues (--resume) instead of starting over and
    #   overwriting metrics.csv;
    # - SIGTERM (pod deletion, node drain) is passed on: navrl saves a checkpoint and exits,
    #   and the next pod resumes;
    # - a run that ended by itself leaves FINISHED in its directory and the container idles
    #   instead of training again, so kubectl cp can fetch the results.
    set -u
    dir=${NAVRL_RUN_DIR:?NAVRL_RUN_DIR must name the run directory on the volume}
    mkdir -p "$dir"
    idle() {
      echo "learner: $1; idling so that kubectl cp can fetch $dir" \
           "(new run: change NAVRL_RUN_DIR or delete $dir/FINISHED)"
      sleeper=
      trap 'kill $sleeper 2>/dev/null; wait $sleeper; exit 0' TERM INT
      while :; do sleep 3600 & sleeper=$!; wait $sleeper; done
    }
    if [ -e "$dir/FINISHED" ]; then idle "the run in $dir has finished"; fi
    resume=
    if [ -e "$dir/checkpoints/latest.ckpt" ]; then
      resume=--resume
      echo "learner: resuming from $dir/checkpoints/latest.ckpt"
    fi
    stopping=0
    navrl learner --config /etc/navrl/config.yaml --set "run.run_dir=$dir" $resume "$@" &
    pid=$!
    trap 'stopping=1; kill -TERM "$pid" 2>/dev/null' TERM INT
    rc=0
    wait "$pid" || rc=$?
    # A trapped signal interrupts wait; wait again for navrl's own exit code.
    while kill -0 "$pid" 2>/dev/null; do rc=0; wait "$pid" || rc=$?; done
    if [ "$stopping" = 0 ] && [ "$rc" = 0 ]; then
      date -u +%Y-%m-%dT%H:%M:%SZ > "$dir/FINISHED"
      idle "the run in $dir has finished"
    fi
    exit "$rc"

  actor.sh: |
    #!/bin/sh
    # An actor with an id unique in the run. A Deployment's pods have no index, so the id is
    # the low 20 bits of the pod's IPv4 address (navrl accepts 0..2^20): pod addresses are
    # unique in the cluster, so the ids are too while the cluster's pod CIDR is /12 or
    # narrower (kubeadm/flannel 10.244.0.0/16, Calico /16, GKE /14, EKS: the VPC's).
    set -eu
    ip=${POD_IP:?POD_IP must be the pod IPv4 address (downward API status.podIP)}
    case "$ip" in
      *.*.*.*) ;;
      *) echo "actor: POD_IP '$ip' is not IPv4; navrl's discovery needs IPv4" >&2; exit 1 ;;
    esac
    IFS=. read -r a b c d <<EOF
    $ip
    EOF
    id=$(( (b % 16) * 65536 + c * 256 + d ))
    exec navrl actor --id "$id" --config /etc/navrl/config.yaml "$@"

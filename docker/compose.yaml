# navrl on one Docker host: a Fast DDS discovery server, the learner and N actors, all from
# the image of docker/Dockerfile, on a user-defined bridge network (DESIGN.md §8: UDPv4 plus a
# discovery server, no multicast, no shared memory between containers).
#
#   docker compose -f docker/compose.yaml build
#   docker compose -f docker/compose.yaml up -d --scale actor=4      # 4 actors, 1 core each
#   docker compose -f docker/compose.yaml logs -f learner
#   docker compose -f docker/compose.yaml up -d --scale actor=8      # add actors at any time
#   docker compose -f docker/compose.yaml down                       # stop; add -v to delete the runs volume
#
# Variables (environment or an .env file beside this one): NAVRL_RUN_ID (topic prefix and
# run directory, default "compose"), NAVRL_PRESET (fast or thesis), NAVRL_MINUTES (training
# budget, default 15), NAVRL_LEARNER_FLAGS (e.g. "--resume" to continue a run).
#
# Results: the learner writes /runs/$NAVRL_RUN_ID (metrics.csv, plots/training.png,
# summary.json, checkpoints/latest.ckpt, config.yaml) on the named volume "navrl-runs".
# Copy them out, also after the learner has stopped:
#   docker cp "$(docker compose -f docker/compose.yaml ps -aq learner)":/runs/compose ./runs/
# Process logs are the containers' output (docker compose logs).
#
# When the budget is used the learner saves its checkpoint, tells the actors to stop and
# exits; the actors exit 0 and stay down (restart: on-failure). A second "up" with the same
# NAVRL_RUN_ID starts that run again from scratch in the same directory, overwriting it,
# unless NAVRL_LEARNER_FLAGS=--resume is given. The learner is not restarted by itself
# (a restart without --resume would overwrite the run); continue a stopped or crashed one:
#   NAVRL_LEARNER_FLAGS=--resume docker compose -f docker/compose.yaml up -d learner
#
# Actor ids must be unique per run. Compose gives a scaled replica no index it can read, so
# the actor takes the low 20 bits of its IPv4 address on the compose network (navrl accepts
# ids 0..2^20): addresses are unique on the network, so the ids are too for any subnet of
# /12 or narrower (Docker's default pools hand out /16 or /20); the actor refuses to start on
# a wider one rather than risk a collision.
#
# Fast DDS asks for 8 MiB UDP socket buffers (deploy/dds/multihost.xml); the kernel clamps
# them to the host's net.core.rmem_max / wmem_max, so raise those on the Docker host for
# faster weight broadcasts (sysctl -w net.core.rmem_max=8388608 net.core.wmem_max=8388608).

# DDS Security (README, Transport): not with this file's discovery server. Fast DDS 2.9's
# server cannot relay secured participants, and navrl refuses dds.security with
# dds.discovery. For a secured run on one Docker host, drop the discovery service. Mount
# the certificates read-only, and give every container `--dds-profile local --security
# /certs` (multicast discovery passes on this user-defined bridge):
#   volumes: ["./certs:/certs:ro"]     # from `navrl security init --out certs --actors N`
# The learner needs ca_cert.pem, governance.smime and learner/; each actor its own
# actor_<id>/ (or the shared actor/). Never mount ca_key.pem.

x-navrl: &navrl
  image: navrl:latest
  build:
    context: ..
    dockerfile: docker/Dockerfile
  networks: [navrl]
  environment:
    NAVRL_DISCOVERY: discovery:11811

services:
  discovery:
    <<: *navrl
    # The image's ENTRYPOINT is navrl; the server comes from Debian's fastdds-tools, which
    # deploy/install-deps.sh installs. -b keeps a backup file in the working directory (this
    # container's own /runs volume), so a restarted server knows the running processes again.
    entrypoint: ["fast-discovery-server"]
    command: ["-i", "0", "-l", "0.0.0.0", "-p", "11811", "-b"]
    restart: unless-stopped
    cpus: 0.5
    deploy:
      resources:
        limits:
          cpus: "0.5"
          memory: 256M

  learner:
    <<: *navrl
    depends_on: [discovery]
    command: >-
      learner --dds-profile multihost --discovery discovery:11811
      --preset ${NAVRL_PRESET:-fast}
      --set run.run_id=${NAVRL_RUN_ID:-compose}
      --set run.run_dir=/runs/${NAVRL_RUN_ID:-compose}
      --set train.max_minutes=${NAVRL_MINUTES:-15}
      ${NAVRL_LEARNER_FLAGS:-}
    volumes:
      - runs:/runs
    restart: "no"
    # On SIGTERM the learner saves a checkpoint, the plot and summary.json before it exits.
    stop_grace_period: 2m
    cpus: 2.0
    deploy:
      resources:
        limits:
          cpus: "2.0"
          memory: 4G

  actor:
    # Scalable: no container_name, no ports, no fixed hostname or address.
    <<: *navrl
    depends_on: [discovery]
    entrypoint: ["/bin/sh", "-c"]
    command:
      - |
        set -eu
        addr=$$(ip -4 -o addr show scope global | awk '{print $$4; exit}')
        case "$$addr" in
          *.*.*.*/*) ;;
          *) echo "actor: no IPv4 address on the compose network (ip -4 addr: '$$addr')" >&2; exit 1 ;;
        esac
        if [ "$${addr#*/}" -lt 12 ]; then
          echo "actor: network $$addr is wider than /12; ids from the address could collide" >&2
          exit 1
        fi
        IFS=. read -r a b c d <<EOF
        $${addr%/*}
        EOF
        id=$$(( (b % 16) * 65536 + c * 256 + d ))
        exec navrl actor --id "$$id" --dds-profile multihost --discovery discovery:11811 --preset ${NAVRL_PRESET:-fast} --set run.run_id=${NAVRL_RUN_ID:-compose}
    restart: on-failure
    stop_grace_period: 30s
    cpus: 1.0
    deploy:
      resources:
        limits:
          cpus: "1.0"
          memory: 1G

volumes:
  runs:
    name: navrl-runs

networks:
  navrl:
    driver: bridge

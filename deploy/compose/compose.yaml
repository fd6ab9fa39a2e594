# The stewart deployment in containers: one platform (plant, controller, cueing, recorder) on
# one DDS domain over the compose network, secured by default (the pki service makes the site
# PKI on a volume once). docs/deploy.md.
#
#   docker compose -f deploy/compose/compose.yaml up -d              # build the image first:
#   docker build -t localhost/stewart:latest -f deploy/compose/Containerfile .
#   docker compose -f deploy/compose/compose.yaml --profile host up  # + the host demo
#   STEWART_CONFIG=./config/lockstep.toml docker compose ... up      # the paper, lockstep
#
# Variables: STEWART_IMAGE (the image), STEWART_CONFIG (the one config file every service
# reads, relative to this file), STEWART_DDS_XML (cyclonedds-compose.xml: multicast discovery
# on the compose network; cyclonedds-compose-peers.xml: unicast peers by service name),
# STEWART_RUN (the recording's and statistics' name on the recordings volume),
# STEWART_DOMAIN (the DDS domain id).
#
# Restarts never engage: a service that dies is restarted (on-failure) and comes back idle;
# the plant latches the fault and parks, and only an operator's RESET + ENGAGE resumes.
# podman-compose 1.0.3 knows no profiles nor depends_on conditions: name the services
# (`podman-compose up -d plant`) and see deploy/compose-test.sh for the order it takes.

x-stewart: &stewart
  image: ${STEWART_IMAGE:-localhost/stewart:latest}
  restart: on-failure
  init: true
  stop_grace_period: 15s
  networks: [dds]
  volumes:
    - ${STEWART_CONFIG:-./config/realtime.toml}:/etc/stewart/stewart.toml:ro
    - pki:/pki
    - recordings:/data
  environment:
    CYCLONEDDS_URI: file:///etc/stewart/${STEWART_DDS_XML:-cyclonedds-compose.xml}
  healthcheck:
    # healthy: on the domain with its readers and writers (the plant: publishing states)
    test: ["CMD", "test", "-f", "/tmp/stewart.healthy"]
    interval: 2s
    timeout: 2s
    retries: 30
    start_period: 2s

services:
  # The site PKI (deploy/security/make-pki.sh) on the pki volume: made once, kept on restarts.
  pki:
    <<: *stewart
    restart: "no"
    healthcheck: {test: ["NONE"]}
    command: ["bash", "/usr/local/share/stewart/security/make-pki.sh", "/pki/site"]

  controller:
    <<: *stewart
    depends_on:
      pki: {condition: service_completed_successfully}
    command: ["stewart-controller", "--config", "/etc/stewart/stewart.toml",
              "--domain", "${STEWART_DOMAIN:-0}", "--health-file", "/tmp/stewart.healthy",
              "--summary", "/data/${STEWART_RUN:-run}.controller.json"]

  cueing:
    <<: *stewart
    depends_on:
      pki: {condition: service_completed_successfully}
    command: ["stewart-cueing", "--config", "/etc/stewart/stewart.toml",
              "--domain", "${STEWART_DOMAIN:-0}", "--health-file", "/tmp/stewart.healthy",
              "--summary", "/data/${STEWART_RUN:-run}.cueing.json"]

  recorder:
    <<: *stewart
    depends_on:
      controller: {condition: service_healthy}
      cueing: {condition: service_healthy}
    command: ["stewart-recorder", "--config", "/etc/stewart/stewart.toml",
              "--domain", "${STEWART_DOMAIN:-0}", "--health-file", "/tmp/stewart.healthy",
              "--wait-for-controllers", "1",
              "--output", "/data/${STEWART_RUN:-run}.mcap",
              "--summary", "/data/${STEWART_RUN:-run}.recorder.json"]

  plant:
    <<: *stewart
    depends_on:
      controller: {condition: service_healthy}
      cueing: {condition: service_healthy}
      recorder: {condition: service_healthy}
    command: ["stewart-plant", "--config", "/etc/stewart/stewart.toml",
              "--domain", "${STEWART_DOMAIN:-0}", "--health-file", "/tmp/stewart.healthy",
              "--summary", "/data/${STEWART_RUN:-run}.plant.json"]

  # A flight-sim host stand-in: pose demands as identity host-<platform>. ENGAGE, PARK, RESET
  # are an operator's (identity operator-<platform>): `run --rm host-demo stewart-host-demo
  # --config /etc/stewart/stewart.toml --request engage`.
  host-demo:
    <<: *stewart
    profiles: [host]
    restart: "no"
    depends_on:
      plant: {condition: service_healthy}
    command: ["stewart-host-demo", "--config", "/etc/stewart/stewart.toml",
              "--domain", "${STEWART_DOMAIN:-0}", "--health-file", "/tmp/stewart.healthy",
              "--profile", "sine", "--duration", "60"]

  # X-Plane's UDP DATA output -> VehicleMotion (set X-Plane's data target to this host's port).
  xplane-bridge:
    <<: *stewart
    profiles: [xplane]
    depends_on:
      plant: {condition: service_healthy}
    ports: ["${STEWART_XPLANE_BIND:-127.0.0.1}:49000:49000/udp"]
    command: ["stewart-xplane-bridge", "--config", "/etc/stewart/stewart.toml",
              "--domain", "${STEWART_DOMAIN:-0}", "--health-file", "/tmp/stewart.healthy",
              "--address", "0.0.0.0", "--port", "49000"]

networks:
  dds: {}

volumes:
  pki: {}
  recordings: {}

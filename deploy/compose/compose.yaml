# The stewart deployment in containers: one platform (plant, controller, cueing, recorder) on
# one DDS domain over the compose network, secured by default (the pki service makes the site
# PKI once; each service sees only its own identity). docs/deploy.md.
#
#   docker compose -f deploy/compose/compose.yaml up -d              # build the image first:
#   docker build -t localhost/stewart:latest -f deploy/compose/Containerfile .
#   docker compose -f deploy/compose/compose.yaml run --rm operator --request engage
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
# the plant latches the fault and parks, and only an operator's RESET + ENGAGE resumes. (The
# lockstep config starts engaged, as the paper's experiment does: a lockstep plant that
# crashed would rerun the scenario from its start.)
# podman-compose 1.0.3 knows no profiles nor depends_on conditions: name the services
# (`podman-compose up -d plant`) and see deploy/compose-test.sh for the order it takes.

x-stewart: &stewart
  image: ${STEWART_IMAGE:-localhost/stewart:latest}
  restart: on-failure
  init: true
  stop_grace_period: 15s
  networks: [dds]
  # volumes: per service (the config, the recordings, and that service's own PKI volume)
  environment:
    CYCLONEDDS_URI: file:///etc/stewart/${STEWART_DDS_XML:-cyclonedds-compose.xml}
  tmpfs: [/tmp]  # the health file: a restarted container starts without one
  healthcheck:
    # healthy: on the domain with its readers and writers (the plant: publishing states)
    test: ["CMD", "test", "-f", "/tmp/stewart.healthy"]
    interval: 2s
    timeout: 2s
    retries: 30
    start_period: 2s

services:
  # The site PKI (deploy/compose/pki.sh): made once on pki-ca, the only volume with a CA key;
  # each service's volume gets the CA certificates, the governance and its own identity only.
  pki:
    <<: *stewart
    restart: "no"
    healthcheck: {test: ["NONE"]}
    volumes:
      - pki-ca:/pki/ca
      - pki-plant:/pki/plant
      - pki-controller:/pki/controller
      - pki-cueing:/pki/cueing
      - pki-recorder:/pki/recorder
      - pki-host:/pki/host
      - pki-operator:/pki/operator
    command: ["bash", "/usr/local/share/stewart/compose-pki.sh"]

  controller:
    <<: *stewart
    volumes:
      - ${STEWART_CONFIG:-./config/realtime.toml}:/etc/stewart/stewart.toml:ro
      - recordings:/data
      - pki-controller:/pki:ro
    depends_on:
      pki: {condition: service_completed_successfully}
    command: ["stewart-controller", "--config", "/etc/stewart/stewart.toml",
              "--domain", "${STEWART_DOMAIN:-0}", "--health-file", "/tmp/stewart.healthy",
              "--summary", "/data/${STEWART_RUN:-run}.controller.json"]

  cueing:
    <<: *stewart
    volumes:
      - ${STEWART_CONFIG:-./config/realtime.toml}:/etc/stewart/stewart.toml:ro
      - recordings:/data
      - pki-cueing:/pki:ro
    depends_on:
      pki: {condition: service_completed_successfully}
    command: ["stewart-cueing", "--config", "/etc/stewart/stewart.toml",
              "--domain", "${STEWART_DOMAIN:-0}", "--health-file", "/tmp/stewart.healthy",
              "--summary", "/data/${STEWART_RUN:-run}.cueing.json"]

  recorder:
    <<: *stewart
    volumes:
      - ${STEWART_CONFIG:-./config/realtime.toml}:/etc/stewart/stewart.toml:ro
      - recordings:/data
      - pki-recorder:/pki:ro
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
    volumes:
      - ${STEWART_CONFIG:-./config/realtime.toml}:/etc/stewart/stewart.toml:ro
      - recordings:/data
      - pki-plant:/pki:ro
    depends_on:
      controller: {condition: service_healthy}
      cueing: {condition: service_healthy}
      recorder: {condition: service_healthy}
    command: ["stewart-plant", "--config", "/etc/stewart/stewart.toml",
              "--domain", "${STEWART_DOMAIN:-0}", "--health-file", "/tmp/stewart.healthy",
              "--summary", "/data/${STEWART_RUN:-run}.plant.json"]

  # A flight-sim host stand-in: pose demands as identity host-0.
  host-demo:
    <<: *stewart
    volumes:
      - ${STEWART_CONFIG:-./config/realtime.toml}:/etc/stewart/stewart.toml:ro
      - recordings:/data
      - pki-host:/pki:ro
    profiles: [host]
    restart: "no"
    depends_on:
      plant: {condition: service_healthy}
    command: ["stewart-host-demo", "--config", "/etc/stewart/stewart.toml",
              "--domain", "${STEWART_DOMAIN:-0}", "--health-file", "/tmp/stewart.healthy",
              "--profile", "sine", "--duration", "60"]

  # The operator: ENGAGE, PARK, ESTOP, RESET as identity operator-0 (the host may not):
  #   run --rm operator --request engage
  operator:
    <<: *stewart
    profiles: [operator]
    restart: "no"
    healthcheck: {test: ["NONE"]}
    depends_on:
      pki: {condition: service_completed_successfully}
    volumes:
      - ${STEWART_CONFIG:-./config/realtime.toml}:/etc/stewart/stewart.toml:ro
      - pki-operator:/pki:ro
    entrypoint: ["stewart-host-demo", "--config", "/etc/stewart/stewart.toml",
                 "--domain", "${STEWART_DOMAIN:-0}"]
    command: ["--request", "engage"]

  # X-Plane's UDP DATA output -> VehicleMotion (set X-Plane's data target to this host's port).
  xplane-bridge:
    <<: *stewart
    volumes:
      - ${STEWART_CONFIG:-./config/realtime.toml}:/etc/stewart/stewart.toml:ro
      - recordings:/data
      - pki-host:/pki:ro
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
  recordings: {}
  pki-ca: {}
  pki-plant: {}
  pki-controller: {}
  pki-cueing: {}
  pki-recorder: {}
  pki-host: {}
  pki-operator: {}

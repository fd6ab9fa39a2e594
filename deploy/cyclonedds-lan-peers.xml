<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 for a platform LAN without multicast (docs/deploy.md): unicast discovery
     to the machines in STEWART_DDS_PEERS (comma-separated addresses or host names; a name
     that does not resolve is logged and skipped). STEWART_DDS_INTERFACE as in
     cyclonedds-lan.xml. Ports: UDP 7410 + 250 * domain + 2 * participant index (and + 1). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${STEWART_DDS_INTERFACE:?set STEWART_DDS_INTERFACE to this machine's interface on the platform LAN}"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="${STEWART_DDS_PEERS:?set STEWART_DDS_PEERS to the platform machines' addresses, comma-separated}"/>
      </Peers>
      <LeaseDuration>5 s</LeaseDuration>
      <SPDPInterval>1 s</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>

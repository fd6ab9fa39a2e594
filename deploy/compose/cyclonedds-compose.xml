<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 in a container of the compose deployment: the container's own interface
     on the compose bridge network, discovery by multicast (SPDP to 239.255.0.1), data by
     unicast (each loop topic has one to three readers). Leases and participant indices as in
     deploy/cyclonedds-loopback.xml. The unicast-peers variant: cyclonedds-compose-peers.xml. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface autodetermine="true"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <LeaseDuration>5 s</LeaseDuration>
      <SPDPInterval>1 s</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>

<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 for a platform's LAN (several machines; docs/deploy.md).
     STEWART_DDS_INTERFACE names this machine's interface on that LAN (required: a machine on
     a motion-platform LAN usually has several). Discovery by multicast (SPDP to 239.255.0.1,
     UDP 7400 + 250 * domain), data by unicast (UDP 7410 + 250 * domain + 2 * participant
     index, and 7411 + ...). A LAN without multicast: cyclonedds-lan-peers.xml. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${STEWART_DDS_INTERFACE:?set STEWART_DDS_INTERFACE to this machine's interface on the platform LAN}"/>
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

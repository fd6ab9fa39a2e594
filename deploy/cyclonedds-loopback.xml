<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 configuration of the loopback deployment: loopback only, no multicast,
     unicast discovery to 127.0.0.1. Verified with Debian 12's cyclonedds 0.10.2.
     - MaxAutoParticipantIndex: the default 9 allows ten participants per host and domain
       ("Failed to find a free participant index" after that); raised for hosts, tools and
       subscribers (several platforms on one domain).
     - LeaseDuration: how long a killed peer stays "alive" (default 10 s); 1 s here, and the
       control topics add AUTOMATIC liveliness with a 1 s lease and a command DEADLINE. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <LeaseDuration>1 s</LeaseDuration>
    </Discovery>
  </Domain>
</CycloneDDS>

<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 configuration of the loopback deployment: loopback only, no multicast,
     unicast discovery to 127.0.0.1. Verified with Debian 12's cyclonedds 0.10.2.
     - MaxAutoParticipantIndex: the default 9 allows ten participants per host and domain
       ("Failed to find a free participant index" after that); raised for hosts, tools and
       subscribers (several platforms on one domain).
     - LeaseDuration: how long a silent peer stays known (default 10 s). 5 s here: a paused
       machine or a network outage shorter than that keeps every match (same DDS handles, no
       re-discovery, no history sent again), and a killed peer is forgotten after 5 s. The
       platform's safety does not wait for it: the plant's command deadline, the control
       topics' AUTOMATIC liveliness (1 s) and the hot standby's own lease act first. -->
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
      <LeaseDuration>5 s</LeaseDuration>
      <SPDPInterval>1 s</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>

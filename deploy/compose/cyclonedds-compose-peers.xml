<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 in a container of the compose deployment, for networks that carry no
     multicast: no multicast at all, unicast discovery to the services by their compose names
     (resolved by the compose network's DNS when the process starts; a peer that is not up yet
     is contacted once it is, through its own discovery messages). One-off containers (an
     operator's `run --rm`) reach the services through this list and are found back the same
     way. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface autodetermine="true"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="plant"/>
        <Peer address="controller"/>
        <Peer address="cueing"/>
        <Peer address="recorder"/>
      </Peers>
      <LeaseDuration>5 s</LeaseDuration>
      <SPDPInterval>1 s</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>

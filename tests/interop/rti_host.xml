<?xml version="1.0" encoding="UTF-8"?>
<!-- A flight-sim host written against RTI Connext (XML Application Creation, loaded by
     rti_host.js through npm's rticonnextdds-connector) that drives the platform over DDS on
     loopback next to the Cyclone DDS 0.10.2 services (tests/interop/foreign_host_test.sh rti).

     Types: idl/stewart.idl, module stewart::msg, member for member (names, order, widths,
     array bounds, sequence bounds, keys). Every struct is extensibility="final" as the IDL says
     (@final): RTI reads a struct without the annotation as appendable, Cyclone as final, and the
     two never match; final types travel as plain XCDR1 on both sides. Enums carry no annotation,
     as in the IDL (32-bit, ordinals from 0: the same four bytes on the wire either way).

     QoS: common/dds/topics.cc (TopicQos), docs/service.md "QoS and why", and the partition
     stewart/platform/<id> of every writer and reader of a platform's services
     (common/security/identity.cc, PlatformPartition).

     Discovery and transport: deploy/cyclonedds-loopback.xml (127.0.0.1 only, no multicast,
     unicast SPDP to 127.0.0.1 at participant indices 0..60; Cyclone and RTI both use the RTPS
     standard port mapping, 7400 + 250·domain + 10 + 2·index).

     $(STEWART_RTI_DOMAIN) and $(STEWART_RTI_PLATFORM_ID) are environment variables that
     rti_host.js sets from its options before it loads this file (RTI XML expands $(NAME)). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://community.rti.com/schema/current/rti_dds_profiles.xsd">

  <types>
    <module name="stewart">
      <module name="msg">
        <enum name="PlatformModeKind">
          <enumerator name="MODE_POWER_UP"/>
          <enumerator name="MODE_IDLE"/>
          <enumerator name="MODE_ENGAGING"/>
          <enumerator name="MODE_ENGAGED"/>
          <enumerator name="MODE_PARKING"/>
          <enumerator name="MODE_FAULT"/>
          <enumerator name="MODE_ESTOP"/>
        </enum>
        <enum name="ForceSourceKind">
          <enumerator name="FORCE_BRAKES"/>
          <enumerator name="FORCE_CONTROLLER"/>
          <enumerator name="FORCE_LOCAL_LAW"/>
          <enumerator name="FORCE_RIDE_THROUGH"/>
        </enum>
        <enum name="SafetyEventKind">
          <enumerator name="EVENT_COMMAND_REFUSED"/>
          <enumerator name="EVENT_REFERENCE_REFUSED"/>
          <enumerator name="EVENT_ENGAGE_REFUSED"/>
          <enumerator name="EVENT_RESET_REFUSED"/>
          <enumerator name="EVENT_BOUND"/>
          <enumerator name="EVENT_UNBOUND"/>
        </enum>
        <enum name="ModeRequestKind">
          <enumerator name="REQUEST_ENGAGE"/>
          <enumerator name="REQUEST_PARK"/>
          <enumerator name="REQUEST_ESTOP"/>
          <enumerator name="REQUEST_RESET"/>
        </enum>

        <struct name="PoseDemand" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="seq" type="uint64"/>
          <member name="stamp_ns" type="int64"/>
          <member name="pose" type="float64" arrayDimensions="6"/>
          <member name="has_rates" type="boolean"/>
          <member name="pose_dot" type="float64" arrayDimensions="6"/>
          <member name="pose_ddot" type="float64" arrayDimensions="6"/>
          <member name="platform_time" type="float64"/>
        </struct>

        <struct name="VehicleMotion" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="seq" type="uint64"/>
          <member name="stamp_ns" type="int64"/>
          <member name="specific_force" type="float64" arrayDimensions="3"/>
          <member name="angular_velocity" type="float64" arrayDimensions="3"/>
          <member name="attitude" type="float64" arrayDimensions="3"/>
          <member name="platform_time" type="float64"/>
        </struct>

        <struct name="Reference" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="seq" type="uint64"/>
          <member name="stamp_ns" type="int64"/>
          <member name="state_seq" type="uint64"/>
          <member name="platform_time" type="float64"/>
          <member name="pose" type="float64" arrayDimensions="6"/>
          <member name="pose_dot" type="float64" arrayDimensions="6"/>
          <member name="pose_ddot" type="float64" arrayDimensions="6"/>
          <member name="demand_seq" type="int64"/>
        </struct>

        <struct name="PlatformState" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="seq" type="uint64"/>
          <member name="stamp_ns" type="int64"/>
          <member name="platform_time" type="float64"/>
          <member name="pose" type="float64" arrayDimensions="6"/>
          <member name="pose_dot" type="float64" arrayDimensions="6"/>
          <member name="leg_length" type="float64" arrayDimensions="6"/>
          <member name="leg_rate" type="float64" arrayDimensions="6"/>
          <member name="leg_force" type="float64" arrayDimensions="6"/>
          <member name="fk_iterations" type="uint32"/>
          <member name="fk_residual" type="float64"/>
          <member name="mode" type="nonBasic" nonBasicTypeName="stewart::msg::PlatformModeKind"/>
          <member name="fault_bits" type="uint32"/>
          <member name="force_source" type="nonBasic"
                  nonBasicTypeName="stewart::msg::ForceSourceKind"/>
          <member name="controller_guid" type="uint64" arrayDimensions="2"/>
        </struct>

        <struct name="ActuatorCommand" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="seq" type="uint64"/>
          <member name="stamp_ns" type="int64"/>
          <member name="state_seq" type="uint64"/>
          <member name="leg_force" type="float64" arrayDimensions="6"/>
        </struct>

        <struct name="ControllerStatus" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="seq" type="uint64"/>
          <member name="stamp_ns" type="int64"/>
          <member name="state_seq" type="uint64"/>
          <member name="platform_time" type="float64"/>
          <member name="error" type="float64" arrayDimensions="6"/>
          <member name="sliding" type="float64" arrayDimensions="6"/>
          <member name="saturated_mask" type="uint32"/>
          <member name="status" type="uint32"/>
        </struct>

        <struct name="ModeRequest" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="seq" type="uint64"/>
          <member name="stamp_ns" type="int64"/>
          <member name="request" type="nonBasic"
                  nonBasicTypeName="stewart::msg::ModeRequestKind"/>
        </struct>

        <struct name="PlatformMode" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="seq" type="uint64"/>
          <member name="stamp_ns" type="int64"/>
          <member name="mode" type="nonBasic" nonBasicTypeName="stewart::msg::PlatformModeKind"/>
          <member name="fault_bits" type="uint32"/>
        </struct>

        <struct name="SafetyEvent" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="seq" type="uint64"/>
          <member name="stamp_ns" type="int64"/>
          <member name="platform_time" type="float64"/>
          <member name="kind" type="nonBasic" nonBasicTypeName="stewart::msg::SafetyEventKind"/>
          <member name="reason" type="uint32"/>
          <member name="writer_guid" type="uint64" arrayDimensions="2"/>
          <member name="state_seq" type="uint64"/>
          <member name="count" type="uint64"/>
        </struct>

        <struct name="ReferenceBatch" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="samples" type="nonBasic" nonBasicTypeName="stewart::msg::Reference"
                  sequenceMaxLength="32"/>
        </struct>
        <struct name="PlatformStateBatch" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="samples" type="nonBasic" nonBasicTypeName="stewart::msg::PlatformState"
                  sequenceMaxLength="32"/>
        </struct>
        <struct name="ActuatorCommandBatch" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="samples" type="nonBasic"
                  nonBasicTypeName="stewart::msg::ActuatorCommand" sequenceMaxLength="32"/>
        </struct>
        <struct name="ControllerStatusBatch" extensibility="final">
          <member name="platform_id" type="uint32" key="true"/>
          <member name="samples" type="nonBasic"
                  nonBasicTypeName="stewart::msg::ControllerStatus" sequenceMaxLength="32"/>
        </struct>
      </module>
    </module>
  </types>

  <qos_library name="StewartRtiHostQos">
    <!-- Base profile: the participant and what every writer and reader shares. -->
    <qos_profile name="Host">
      <domain_participant_qos>
        <!-- What the recorder and `stewart-telemetry summary` show as this participant's
             identity (its USER_DATA, as the services put "stewart <role>" in theirs): the ASCII
             bytes of "rti-connext stewart-host". -->
        <user_data>
          <!-- RTI XML writes an octet sequence as comma-separated bytes. -->
          <value>114,116,105,45,99,111,110,110,101,120,116,32,115,116,101,119,97,114,116,45,104,111,115,116</value>
        </user_data>
        <participant_name>
          <name>stewart-rti-host</name>
        </participant_name>
        <!-- UDPv4 only: RTI's default transports also include shared memory (SHMEM), which
             Cyclone does not speak; with it RTI would announce SHMEM locators too and could
             try them first for peers on this host. -->
        <transport_builtin>
          <mask>UDPv4</mask>
        </transport_builtin>
        <discovery>
          <!-- Unicast discovery to 127.0.0.1 at participant indices 0..60, as Cyclone's
               <Peer address="127.0.0.1"/> with MaxAutoParticipantIndex 60 probes. RTI's default
               peers include the multicast group 239.255.0.1, which Cyclone (AllowMulticast
               false) never joins. -->
          <initial_peers>
            <element>60@builtin.udpv4://127.0.0.1</element>
          </initial_peers>
          <!-- No multicast discovery receive address (RTI's default is 239.255.0.1): nothing
               but loopback unicast is announced or listened on. -->
          <multicast_receive_addresses/>
          <accept_unknown_peers>true</accept_unknown_peers>
        </discovery>
        <discovery_config>
          <!-- How long the Cyclone peers keep this participant after it disappears without
               saying goodbye (RTI's default is 100 s; the services use 5 s among themselves, as here).
               A killed host then stops counting as a state reader in seconds. -->
          <participant_liveliness_lease_duration>
            <sec>5</sec><nanosec>0</nanosec>
          </participant_liveliness_lease_duration>
          <participant_liveliness_assert_period>
            <sec>1</sec><nanosec>0</nanosec>
          </participant_liveliness_assert_period>
        </discovery_config>
        <resource_limits>
          <!-- Do not send TypeObjects in endpoint discovery. The structs are final and their
               members identical, yet for the types that carry an enum (PlatformState and
               ModeRequest here; PlatformMode and SafetyEvent too) RTI's type object and Cyclone 0.10.2's
               type information disagree, and RTI then silently refuses the match. Without a
               type object both sides fall back to matching by type name, which is what the IDL
               guarantees here: the same stewart::msg names, the same final layout. -->
          <type_object_max_serialized_length>0</type_object_max_serialized_length>
        </resource_limits>
        <property>
          <value>
            <!-- Send and receive on the loopback interface only (the services bind
                 127.0.0.1; nothing of this test may leave the host). -->
            <element>
              <name>dds.transport.UDPv4.builtin.parent.allow_interfaces</name>
              <value>127.0.0.1</value>
            </element>
            <!-- RTI skips the loopback interface when it finds other interfaces unless told
                 otherwise; here it is the only one allowed. -->
            <element>
              <name>dds.transport.UDPv4.builtin.ignore_loopback_interface</name>
              <value>0</value>
            </element>
            <!-- No multicast at all (Cyclone's loopback config disables it). -->
            <element>
              <name>dds.transport.UDPv4.builtin.multicast_enabled</name>
              <value>0</value>
            </element>
          </value>
        </property>
      </domain_participant_qos>

      <!-- Every writer and reader of platform <id> is in the partition stewart/platform/<id>
           (PlatformPartition); the recorder reads stewart/platform/*, which matches it. -->
      <publisher_qos>
        <partition>
          <name><element>stewart/platform/$(STEWART_RTI_PLATFORM_ID)</element></name>
        </partition>
      </publisher_qos>
      <subscriber_qos>
        <partition>
          <name><element>stewart/platform/$(STEWART_RTI_PLATFORM_ID)</element></name>
        </partition>
      </subscriber_qos>

      <!-- Common to both writers (TopicQos for the host inputs): reliable, volatile, no
           deadline, automatic liveliness with RTI's infinite lease (offered infinite, requested
           infinite by the Cyclone readers), shared ownership; RTI's defaults for the last
           three, written out so that the match does not depend on them. -->
      <datawriter_qos>
        <reliability>
          <kind>RELIABLE_RELIABILITY_QOS</kind>
          <!-- Cyclone's Reliable() default. -->
          <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability>
          <kind>VOLATILE_DURABILITY_QOS</kind>
        </durability>
        <deadline>
          <period><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></period>
        </deadline>
        <liveliness>
          <kind>AUTOMATIC_LIVELINESS_QOS</kind>
        </liveliness>
        <ownership>
          <kind>SHARED_OWNERSHIP_QOS</kind>
        </ownership>
        <!-- Final types as plain XCDR1, what Cyclone 0.10.2 writes and reads for them (RTI
             7's AUTO could choose XCDR2 for some types). -->
        <representation>
          <value><element>XCDR_DATA_REPRESENTATION</element></value>
        </representation>
        <protocol>
          <rtps_reliable_writer>
            <!-- RTI's default heartbeat period is 3 s: a datagram lost on the way to the
                 cueing or the recorder would wait that long for its repair. 100 ms, and
                 faster while samples are unacknowledged. -->
            <heartbeat_period><sec>0</sec><nanosec>100000000</nanosec></heartbeat_period>
            <fast_heartbeat_period><sec>0</sec><nanosec>20000000</nanosec></fast_heartbeat_period>
            <late_joiner_heartbeat_period>
              <sec>0</sec><nanosec>20000000</nanosec>
            </late_joiner_heartbeat_period>
          </rtps_reliable_writer>
        </protocol>
      </datawriter_qos>

      <datareader_qos>
        <reliability>
          <kind>RELIABLE_RELIABILITY_QOS</kind>
        </reliability>
        <durability>
          <kind>VOLATILE_DURABILITY_QOS</kind>
        </durability>
        <!-- Requested deadline and liveliness infinite: compatible with the plant's offered
             AUTOMATIC liveliness with a 1 s lease (a reader may request nothing stricter than
             the writer offers). -->
        <deadline>
          <period><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></period>
        </deadline>
        <liveliness>
          <kind>AUTOMATIC_LIVELINESS_QOS</kind>
        </liveliness>
        <ownership>
          <kind>SHARED_OWNERSHIP_QOS</kind>
        </ownership>
        <representation>
          <value><element>XCDR_DATA_REPRESENTATION</element></value>
        </representation>
        <protocol>
          <rtps_reliable_reader>
            <!-- Acknowledge the plant's heartbeats at once (RTI waits up to 0.5 s by
                 default): the plant's 1 kHz writer then holds little unacknowledged data for
                 this reader. -->
            <min_heartbeat_response_delay><sec>0</sec><nanosec>0</nanosec></min_heartbeat_response_delay>
            <max_heartbeat_response_delay><sec>0</sec><nanosec>0</nanosec></max_heartbeat_response_delay>
          </rtps_reliable_reader>
        </protocol>
      </datareader_qos>
    </qos_profile>

    <!-- PoseDemand writer: TopicQos(kPoseDemandTopic, kWriter) keeps the last 1000 (one second
         at 1 kHz for the recorder's repairs); the cueing reads keep-last 1, the recorder
         keep-all. -->
    <qos_profile name="PoseDemandWriter" base_name="StewartRtiHostQos::Host">
      <datawriter_qos>
        <history>
          <kind>KEEP_LAST_HISTORY_QOS</kind>
          <depth>1000</depth>
        </history>
      </datawriter_qos>
    </qos_profile>

    <!-- ModeRequest writer: TopicQos(kModeRequestTopic, kWriter): keep last 16, volatile (a
         platform that joins late must not engage on a stale request; the host repeats a
         request until the platform's state shows it taken). -->
    <qos_profile name="ModeRequestWriter" base_name="StewartRtiHostQos::Host">
      <datawriter_qos>
        <history>
          <kind>KEEP_LAST_HISTORY_QOS</kind>
          <depth>16</depth>
        </history>
      </datawriter_qos>
    </qos_profile>

    <!-- PlatformState reader: the plant writes at 1 kHz, reliable, keep last 16, AUTOMATIC
         liveliness 1 s. The host takes every 20 ms and wants every state it can count, so it
         keeps the last 200 (200 ms of states) rather than a control reader's 1. -->
    <qos_profile name="PlatformStateReader" base_name="StewartRtiHostQos::Host">
      <datareader_qos>
        <history>
          <kind>KEEP_LAST_HISTORY_QOS</kind>
          <depth>200</depth>
        </history>
      </datareader_qos>
    </qos_profile>
  </qos_library>

  <domain_library name="StewartDomains">
    <domain name="Stewart" domain_id="$(STEWART_RTI_DOMAIN)">
      <!-- The registered names are what discovery compares: Cyclone's idlc names the types
           stewart::msg::<Name>. -->
      <register_type name="stewart::msg::PoseDemand" type_ref="stewart::msg::PoseDemand"/>
      <register_type name="stewart::msg::ModeRequest" type_ref="stewart::msg::ModeRequest"/>
      <register_type name="stewart::msg::PlatformState"
                     type_ref="stewart::msg::PlatformState"/>
      <!-- common/dds/topics.h -->
      <topic name="stewart_pose_demand" register_type_ref="stewart::msg::PoseDemand"/>
      <topic name="stewart_mode_request" register_type_ref="stewart::msg::ModeRequest"/>
      <topic name="stewart_platform_state" register_type_ref="stewart::msg::PlatformState"/>
    </domain>
  </domain_library>

  <domain_participant_library name="StewartRtiHost">
    <domain_participant name="Host" domain_ref="StewartDomains::Stewart">
      <domain_participant_qos base_name="StewartRtiHostQos::Host"/>
      <publisher name="Publisher">
        <publisher_qos base_name="StewartRtiHostQos::Host"/>
        <data_writer name="PoseDemand" topic_ref="stewart_pose_demand">
          <datawriter_qos base_name="StewartRtiHostQos::PoseDemandWriter"/>
        </data_writer>
        <data_writer name="ModeRequest" topic_ref="stewart_mode_request">
          <datawriter_qos base_name="StewartRtiHostQos::ModeRequestWriter"/>
        </data_writer>
      </publisher>
      <subscriber name="Subscriber">
        <subscriber_qos base_name="StewartRtiHostQos::Host"/>
        <data_reader name="PlatformState" topic_ref="stewart_platform_state">
          <datareader_qos base_name="StewartRtiHostQos::PlatformStateReader"/>
        </data_reader>
      </subscriber>
    </domain_participant>
  </domain_participant_library>
</dds>

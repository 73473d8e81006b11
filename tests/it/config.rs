//! The pure pieces under the scenario loader: overrides, key lines, the anomalous-share
//! rewrite and lane geometry.

use cosim::config::{Override, line_of_key};
use cosim::sumo::demand::rewrite_share;
use cosim::sumo::net::{Lane, parse_shape};

#[test]
fn overrides_parse_toml_values_and_fall_back_to_strings() {
    let o: Override = "a.b=3".parse().unwrap();
    assert_eq!(o.key, ["a", "b"]);
    assert_eq!(o.value, toml::Value::Integer(3));
    let o: Override = "x = [1.5, 2]".parse().unwrap();
    assert_eq!(o.value, toml::Value::Array(vec![toml::Value::Float(1.5), toml::Value::Integer(2)]));
    let o: Override = "observation.order=shuffled".parse().unwrap();
    assert_eq!(o.value, toml::Value::String("shuffled".into()));
    assert!("a..b=1".parse::<Override>().is_err());
    assert!("=1".parse::<Override>().is_err());
}

#[test]
fn keys_are_located_by_table_and_name() {
    let text = "name = \"x\"\n[traffic]\ndensity = 1\n[ego]\ndensity = 2\n";
    assert_eq!(line_of_key(text, "name"), Some(1));
    assert_eq!(line_of_key(text, "traffic.density"), Some(3));
    assert_eq!(line_of_key(text, "ego.density"), Some(5));
    assert_eq!(line_of_key(text, "ego"), Some(4));
    assert_eq!(line_of_key(text, "ego.speed"), None);
}

#[test]
fn anomalous_share_rewrites_only_the_traffic_distribution() {
    let text = r#"<additional><vType id="car"/><vTypeDistribution id="other" vTypes="car anomalous" probabilities="1 0"/><vTypeDistribution id="traffic" vTypes="car anomalous" probabilities="1 0"/></additional>"#;
    let out = rewrite_share(text, 0.25).unwrap().unwrap();
    assert!(
        out.contains(
            r#"<vTypeDistribution id="other" vTypes="car anomalous" probabilities="1 0"/>"#
        ),
        "{out}"
    );
    assert!(
        out.contains(r#"id="traffic" vTypes="car anomalous" probabilities="0.75 0.25""#),
        "{out}"
    );
    assert!(out.contains(r#"<vType id="car"/>"#), "{out}");
}

#[test]
fn other_members_keep_their_proportions() {
    let text = r#"<a><vTypeDistribution id="traffic" vTypes="car anomalous truck" probabilities="3 0 1"/></a>"#;
    let out = rewrite_share(text, 0.2).unwrap().unwrap();
    assert!(out.contains(r#"probabilities="0.6 0.2 0.2""#), "{out}");
}

#[test]
fn a_file_without_the_distribution_is_left_alone_and_a_bad_one_refused() {
    assert_eq!(rewrite_share(r#"<a><vType id="x"/></a>"#, 0.5).unwrap(), None);
    let err =
        rewrite_share(r#"<a><vTypeDistribution id="traffic" vTypes="car"/></a>"#, 0.5).unwrap_err();
    assert!(err.contains("no member \"anomalous\""), "{err}");
    let err = rewrite_share(
        r#"<a><vTypeDistribution id="traffic" vTypes="car anomalous" probabilities="1"/></a>"#,
        0.5,
    )
    .unwrap_err();
    assert!(err.contains("2 vTypes but 1 probabilities"), "{err}");
}

#[test]
fn lane_position_at_a_distance_from_the_centre() {
    // A lane heading north towards the origin, 1.6 m east of the axis, ending 7.2 m short.
    let lane = Lane {
        id: "s_0".into(),
        index: 0,
        length: 192.8,
        speed: 13.89,
        width: 3.2,
        shape: parse_shape("1.60,-200.00 1.60,-7.20").unwrap(),
    };
    let pos = lane.position_at_distance_from((0.0, 0.0), 60.0).unwrap();
    let y = -200.0 + pos;
    assert!(((1.6f64).powi(2) + y * y).sqrt() - 60.0 < 1e-6, "pos {pos}");
    assert!((pos - (200.0 - (60.0f64.powi(2) - 1.6f64.powi(2)).sqrt())).abs() < 1e-6, "pos {pos}");
    // Closer than the lane's end, or farther than its start: no such point.
    assert_eq!(lane.position_at_distance_from((0.0, 0.0), 5.0), None);
    assert_eq!(lane.position_at_distance_from((0.0, 0.0), 250.0), None);
    // A bent lane: the search walks from the end backwards over every segment.
    let bent = Lane { shape: parse_shape("-100,0 0,0 0,-50").unwrap(), length: 150.0, ..lane };
    let pos = bent.position_at_distance_from((0.0, -50.0), 80.0).unwrap();
    assert!((pos - (100.0 - (80.0f64.powi(2) - 50.0f64.powi(2)).sqrt())).abs() < 1e-6, "pos {pos}");
    assert_eq!(parse_shape("1,2 3"), None);
}

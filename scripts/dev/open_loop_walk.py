# open-loop: planner -> IK (position mode, CoM target = planned CoM) -> MuJoCo; no DCM feedback
import os, sys; ROOT=os.path.join(os.path.dirname(os.path.abspath(__file__)),'..','..'); sys.path.insert(0,ROOT)
import numpy as np, pinocchio as pin, yaml, math
from dcm_walking.robot.icub import IcubModel, R_world_torso_upright, standing_posture
from dcm_walking.nodes.common import Params
from dcm_walking.nodes.preflight import read_node_config
from dcm_walking.nodes import wbc as W, planner as PL
import sim_bridge.node as SB
from sim_bridge.sim import IcubSim
extra=[a for a in sys.argv[1:] if a.endswith('.yaml')]
speed=float([a for a in sys.argv[1:] if not a.endswith('.yaml')][0]) if len(sys.argv)>1 and not sys.argv[1].endswith('.yaml') else 0.2
argv=['x','--ros-args','--params-file',os.path.join(ROOT,'params','dcm_walking.yaml')]
for e in extra: argv+=['--params-file',e]
cw=read_node_config('dcm_walking.nodes.wbc',argv)
cp=read_node_config('dcm_walking.nodes.planner',argv)
cs=read_node_config('sim_bridge.node',argv+['-p','sensors:=ideal'])
robot=IcubModel(); sim=IcubSim(cs.sim, robot)
from dcm_walking.wbc import WholeBodyIK, WbcReferences
ik=WholeBodyIK(robot, cw['wbc']); q0=standing_posture(robot, cw['posture']); ik.reset(q0)
from dcm_walking.planning import WalkingPlanner
from dcm_walking.planning.walking_planner import InitialState, SolePose
pl=WalkingPlanner(cp['planner']); w=cp['foot_width']
pl.initialize(InitialState(0.0, SolePose(0,w/2,0,0), SolePose(0,-w/2,0,0), (cp['com_x_offset'],0)))
pl.set_goal(speed,0,0,1.0)
Rt=R_world_torso_upright(robot, cw['wbc'].frame_torso); Rb=pin.XYZQUATToSE3(q0[:7]).rotation
Rz=lambda a: pin.utils.rpyToMatrix(0,0,a)
ctrl=cw['wbc'].controlled_joints; idx=robot.joint_indices(ctrl)
T=12.0
import os; FF=os.environ.get('FF','1')=='1'
CH=[];FH=[];LH=[];COP=[];MC=[];PZ=[]
for k in range(int(T/0.01)):
    t=k*0.01; pl.advance(t); pl.ensure_horizon(t); p=pl.state_at(t)
    ref=WbcReferences(np.r_[p.p_world_com[:2], cw['posture'].com_height], np.asarray(p.v_world_com,float),
        pin.SE3(Rz(p.yaw_world_lsole), np.asarray(p.p_world_lsole,float)), np.r_[p.v_world_lsole,0,0,p.yaw_rate_world_lsole],
        pin.SE3(Rz(p.yaw_world_rsole), np.asarray(p.p_world_rsole,float)), np.r_[p.v_world_rsole,0,0,p.yaw_rate_world_rsole],
        pin.Quaternion(p.quat_world_torso[3],*p.quat_world_torso[:3]).matrix() @ Rt, Rz(p.yaw_world_torso) @ Rb)
    ik.set_input(ref); ik.advance(); o=ik.output()
    err=sim.set_command(list(ctrl), o.s_command[idx], o.sdot_command[idx] if FF else None)
    if err: print('cmd', err)
    sim.step_control(0.01)
    st=sim.state(contacts=True)
    fz=sum(c.force_world[2] for c in st.contacts)
    cop=sum(c.pos*c.force_world[2] for c in st.contacts)/fz if fz>1 else np.zeros(3)
    COP.append(cop)
    cc=robot.com(st.base_q)
    MC.append(sum((np.cross(c.pos-cc, c.force_world) for c in st.contacts), np.zeros(3)))
    PZ.append([c.pos[2] for c in st.contacts])
    import mujoco
    mujoco.mj_subtreeVel(sim.model, sim.data)
    rb=sim.model.body('root_link').id
    Lm=sim.data.subtree_angmom[rb].copy(); cm=sim.data.subtree_com[rb].copy(); vm=sim.data.subtree_linvel[rb].copy()
    if k>0:
        Ld=(Lm-Lprev)/0.01; am=(vm-vprev)/0.01
        zmpd_y = cm[1] - cm[2]*am[1]/(9.81+am[2]) + Ld[0]/(robot.mass*(9.81+am[2]))
    else: Ld=np.zeros(3); zmpd_y=0; am=np.zeros(3)
    Lprev, vprev = Lm, vm
    vfull=np.concatenate([st.base_twist_local, st.joint_velocities])
    hg=pin.computeCentroidalMomentum(robot.model, robot.data, st.base_q, vfull); LH.append(hg.angular.copy())
    cg=robot.com(st.base_q).copy(); CH.append(cg); FH.append(sum((c.force_world for c in st.contacts), np.zeros(3)))
    if len(CH)>=3 and os.environ.get("ZMP") and k%int(os.environ.get("ZK","5"))==0:
        a2=(CH[-1]-2*CH[-2]+CH[-3])/1e-4
        Ld=(LH[-1]-LH[-3])/0.02; c=CH[-2]
        pred_y=c[1]-c[2]*a2[1]/(9.81+a2[2]) + Ld[0]/(robot.mass*(9.81+a2[2]))
        print('   t %.2f pred CoP_y %.4f (LIPM part %.4f, Ldot_x %.2f)  contact CoP_y(t-1) %.4f  Mcontact_x %.2f  contact z %s'%(t-0.01, pred_y, c[1]-c[2]*a2[1]/(9.81+a2[2]), Ld[0], COP[-2][1], MC[-2][0], np.round(PZ[-2],4)))
    F=sum((c.force_world for c in st.contacts), np.zeros(3))
    if os.environ.get("ZMP") and k%int(os.environ.get("ZK","5"))==0: print('   F %s  m(a+g) %s ncon %d bodies %s'%(np.round(F,1), np.round(robot.mass*(am+[0,0,9.81]),1), len(st.contacts), sorted({c.body2 for c in st.contacts}|{c.body1 for c in st.contacts})))
    if os.environ.get("ZMP") and k%int(os.environ.get("ZK","5"))==0: print('   mj: Ldot_x %.2f  acc_y %.3f  com_y %.4f  ZMPdyn_y %.4f'%(Ld[0], am[1], cm[1], zmpd_y))
    if os.environ.get("ZMP") and k%int(os.environ.get("ZK","5"))==0 and float(os.environ.get("Z0","1.0"))<t<float(os.environ.get("Z1","4.5")): print('t %.2f cop %.3f %.3f  plan %.3f %.3f  com %.3f %.3f plan %.3f %.3f'%(t,cop[0],cop[1],p.p_world_zmp[0],p.p_world_zmp[1], *robot.com(st.base_q)[:2], *p.p_world_com[:2]))
    if st.fallen: print('FELL at %.2f (%s) x=%.3f'%(t, st.fall_reason, st.base_pose[0])); break
    terr=o.s_command[idx]-st.joint_positions[idx]
    eff=np.abs(st.joint_efforts); lim=robot.effort_limit
    if k%50==0:
        legs=robot.joint_indices(['l_hip_pitch','l_hip_roll','l_knee','l_ankle_pitch','l_ankle_roll','r_hip_roll','r_knee','r_ankle_roll'])
        R=pin.XYZQUATToSE3(st.base_pose[[0,1,2,3,4,5,6]]).rotation @ Rz(np.pi)
        fy=[math.atan2(sim.data.site_xmat[i][3], sim.data.site_xmat[i][0]) for s_,i in sorted(sim._sole_sites.items())]
        fp=[sim.data.site_xpos[i] for s_,i in sorted(sim._sole_sites.items())]
        print('feet yaw %.3f %.3f  Lx %.3f Rx %.3f  plan L %.3f R %.3f'%(fy[0],fy[1],fp[0][0],fp[1][0],p.p_world_lsole[0],p.p_world_rsole[0]))
        print('%.1f base x %.3f y %.3f z %.3f rpy %s | max trk err %.3f (%s) | eff %s / %s'%(t,*st.base_pose[:3], np.round(pin.rpy.matrixToRpy(R),2), np.abs(terr).max(), ctrl[int(np.argmax(np.abs(terr)))], np.round(eff[legs],0), np.round(lim[legs],0)))
else:
    print('OK walked to x=%.3f'%st.base_pose[0])

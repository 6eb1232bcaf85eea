"""An independent scene generator, written without attn's simulator (plain Python, no numpy),
to check attn on scenes whose assumptions differ from attn-sim's: a seated person, 3–5 cube
targets of 6–40 cm at 0.5–2 m in random directions (at least 12° apart), a wall and a desk
scanned at 2.5–3 cm; fixations of 0.8–4 s, one in (targets + 1) on nothing (a random direction); the
head turns instantly and makes `share` of each gaze shift (1.0: straight at the target), with
Gaussian pose noise. Writes poses.csv (optical head axes), scene.xyz, targets.json, labels.csv.

    python3 tests/reference/independent_scenes.py SEED RATE_HZ NOISE_DEG SHARE OUT_DIR
    attn run --poses OUT/poses.csv --scene OUT/scene.xyz --targets OUT/targets.json --out OUT/run
    attn eval --track OUT/run/track.csv --labels OUT/labels.csv --skip-seconds 60

docs/evaluation.md reports attn on six of these (a check, never used to choose).
"""
import math, random, json, sys
# an independent little generator: seated person, targets at various heights, head turns fully
seed=int(sys.argv[1]); rate=float(sys.argv[2]); noise=float(sys.argv[3]); share=float(sys.argv[4]); out=sys.argv[5]
random.seed(seed)
eye=(0.0,0.0,1.2)
targets=[]
names=['monitor','notebook','lamp','box','phone']
for i,n in enumerate(names):
    yaw=random.uniform(-50,50); pitch=random.uniform(-35,10); d=random.uniform(0.5,2.0); size=random.uniform(0.06,0.4)
    c=(eye[0]+d*math.cos(math.radians(pitch))*math.cos(math.radians(yaw)), eye[1]+d*math.cos(math.radians(pitch))*math.sin(math.radians(yaw)), eye[2]+d*math.sin(math.radians(pitch)))
    targets.append((n,c,size))
# separate: drop overlapping (angular distance < 12 deg)
def ang(a,b):
    va=[a[k]-eye[k] for k in range(3)]; vb=[b[k]-eye[k] for k in range(3)]
    na=math.sqrt(sum(x*x for x in va)); nb=math.sqrt(sum(x*x for x in vb))
    return math.degrees(math.acos(max(-1,min(1,sum(va[k]*vb[k] for k in range(3))/na/nb))))
keep=[]
for t in targets:
    if all(ang(t[1],k[1])>12 for k in keep): keep.append(t)
targets=keep
pts=[]
# wall at x=2.5 and desk plane z=0.75, density 3cm, plus the targets' surfaces (cubes)
for i in range(-60,61):
    for j in range(0,70):
        pts.append((2.5, i*0.03, j*0.03))
for i in range(0,80):
    for j in range(-60,61):
        pts.append((0.3+i*0.025, j*0.025, 0.75))
for n,c,s in targets:
    st=s/8
    for a in range(9):
        for b in range(9):
            for face in range(6):
                u=-s/2+a*st; v=-s/2+b*st; h=s/2*(1 if face%2 else -1)
                p=[0,0,0]; ax=face//2
                p[ax]=h; p[(ax+1)%3]=u; p[(ax+2)%3]=v
                pts.append((c[0]+p[0],c[1]+p[1],c[2]+p[2]))
with open(out+'/scene.xyz','w') as f:
    for p in pts: f.write('%.4f %.4f %.4f\n'%p)
json.dump({'frame_id':'world','targets':[{'name':n,'box':{'center':list(c),'size':[s,s,s]}} for n,c,s in targets]},open(out+'/targets.json','w'))
def quat_look(dirv):
    # optical axes: z forward, x right, y down; world up z
    z=dirv; up=(0,0,1)
    x=(z[1]*up[2]-z[2]*up[1], z[2]*up[0]-z[0]*up[2], z[0]*up[1]-z[1]*up[0]); nx=math.sqrt(sum(v*v for v in x)); x=tuple(v/nx for v in x)
    y=(z[1]*x[2]-z[2]*x[1], z[2]*x[0]-z[0]*x[2], z[0]*x[1]-z[1]*x[0])
    m=[[x[0],y[0],z[0]],[x[1],y[1],z[1]],[x[2],y[2],z[2]]]
    tr=m[0][0]+m[1][1]+m[2][2]
    if tr>0:
        s=math.sqrt(tr+1)*2; w=0.25*s; qx=(m[2][1]-m[1][2])/s; qy=(m[0][2]-m[2][0])/s; qz=(m[1][0]-m[0][1])/s
    elif m[0][0]>m[1][1] and m[0][0]>m[2][2]:
        s=math.sqrt(1+m[0][0]-m[1][1]-m[2][2])*2; w=(m[2][1]-m[1][2])/s; qx=0.25*s; qy=(m[0][1]+m[1][0])/s; qz=(m[0][2]+m[2][0])/s
    elif m[1][1]>m[2][2]:
        s=math.sqrt(1+m[1][1]-m[0][0]-m[2][2])*2; w=(m[0][2]-m[2][0])/s; qx=(m[0][1]+m[1][0])/s; qy=0.25*s; qz=(m[1][2]+m[2][1])/s
    else:
        s=math.sqrt(1+m[2][2]-m[0][0]-m[1][1])*2; w=(m[1][0]-m[0][1])/s; qx=(m[0][2]+m[2][0])/s; qy=(m[1][2]+m[2][1])/s; qz=0.25*s
    return qx,qy,qz,w
T=240.0; n=int(T*rate); t0=1_700_000_000_000_000_000
# fixation sequence
seq=[]; t=0.0
while t<T:
    dur=random.uniform(0.8,4.0)
    k=random.randrange(len(targets)+1)
    seq.append((t,t+dur,k)); t+=dur
rest=(1.0,0.0,0.0)
def dirto(c):
    v=[c[k]-eye[k] for k in range(3)]; nv=math.sqrt(sum(x*x for x in v)); return [x/nv for x in v]
lab=open(out+'/labels.csv','w'); lab.write('timestamp_ns,target,pose_valid\n')
pf=open(out+'/poses.csv','w'); pf.write('timestamp_ns,x,y,z,qx,qy,qz,qw\n')
si=0
for i in range(n):
    t=i/rate
    while seq[si][1]<=t: si+=1
    a,b,k=seq[si]
    if k<len(targets):
        name,c,s=targets[k]; d=dirto(c)
    else:
        name='none'; yy=random.Random(int(a*1000)).uniform(-70,70); pp=random.Random(int(a*999)).uniform(-10,20)
        d=[math.cos(math.radians(pp))*math.cos(math.radians(yy)), math.cos(math.radians(pp))*math.sin(math.radians(yy)), math.sin(math.radians(pp))]
    yaw=math.atan2(d[1],d[0])*share; pitch=math.asin(d[2])*share
    yaw+=math.radians(random.gauss(0,noise)); pitch+=math.radians(random.gauss(0,noise))
    dv=(math.cos(pitch)*math.cos(yaw), math.cos(pitch)*math.sin(yaw), math.sin(pitch))
    q=quat_look(dv)
    ts=t0+int(round(t*1e9))
    pf.write('%d,%.4f,%.4f,%.4f,%.6f,%.6f,%.6f,%.6f\n'%(ts,eye[0],eye[1],eye[2],*q))
    lab.write('%d,%s,true\n'%(ts,name))
